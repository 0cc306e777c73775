"""World-clustered uncertainty (prism_plan.metrics.stats, prism_plan.metrics.intervals) against oracles.

Synthetic protocols with a known between-world and within-world variance: the
cluster bootstrap's SE matches the analytic clustered SE, an SE that ignores the
clustering is narrower, the interval covers the truth at about its level; Holm
against a hand-worked example and the step-down definition; the Wilcoxon
p-value against scipy; the summary's intervals belong to the numbers it prints.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.stats import wilcoxon

from prism_plan.metrics import stats
from prism_plan.metrics.summary import METRICS, level_key, summarise
from prism_plan.reporting.paired import choose_baseline, paired_differences


def protocol(rng: np.random.Generator, worlds: int, estimates: int = 5, between: float = 2.0,
             within: float = 0.5, mean: float = 10.0) -> np.ndarray:
    """worlds x estimates: a world effect shared by its estimates plus independent estimate noise."""
    world = rng.normal(0.0, between, size=(worlds, 1))
    return mean + world + rng.normal(0.0, within, size=(worlds, estimates))


def analytic_clustered_se(table: np.ndarray) -> float:
    """SE of the grand mean with worlds as the unit: SD of the per-world means / sqrt(worlds)."""
    means = table.mean(axis=1)
    return float(np.std(means, ddof=1) / math.sqrt(len(means)))


def test_bootstrap_se_matches_the_analytic_clustered_se():
    table = protocol(np.random.default_rng(1), worlds=300)
    interval = stats.cluster_bootstrap(table)
    analytic = analytic_clustered_se(table)
    # The bootstrap's plug-in variance is (n-1)/n of the unbiased one; 2,000 replicates: about 3 % noise.
    assert interval.se == pytest.approx(analytic * math.sqrt(299 / 300), rel=0.08)
    assert interval.mean == pytest.approx(table.mean())
    assert interval.worlds == 300
    # A normal interval of the same SE and the percentile interval agree on symmetric data.
    assert interval.high - interval.low == pytest.approx(2 * 1.96 * analytic, rel=0.12)


def test_an_interval_that_ignores_the_clustering_is_narrower():
    """The issue's table: an SE over all episodes (each world counted once per estimate) or across
    estimates leaves out the variance between worlds."""
    table = protocol(np.random.default_rng(2), worlds=50)
    clustered = stats.cluster_bootstrap(table).se
    naive = float(np.std(table, ddof=1) / math.sqrt(table.size))       # paired.py's se_pairs
    across = float(np.std(table.mean(axis=0), ddof=1) / math.sqrt(5))   # the report's old "noise"
    assert naive < clustered / 1.8
    assert across < clustered / 3
    # The truth: sqrt(between²/worlds + within²/(worlds × estimates)).
    assert clustered == pytest.approx(math.sqrt(4 / 50 + 0.25 / 250), rel=0.3)


def test_the_95_interval_covers_the_true_mean_at_about_its_level():
    rng = np.random.default_rng(3)
    covered = 0
    trials = 300
    for _ in range(trials):
        covered += stats.cluster_bootstrap(protocol(rng, worlds=40), n_boot=500).excludes(10.0) is False
    assert 0.89 <= covered / trials <= 0.99


def test_the_stratified_bootstrap_matches_the_stratified_analytic_se():
    """Levels fixed by design: the overall SE is sqrt(sum over levels of (n_h/N)² s_h² / n_h)."""
    rng = np.random.default_rng(4)
    levels = [protocol(rng, worlds=60, between=b, mean=m) for b, m in ((0.5, 7.0), (3.0, 20.0), (1.0, 12.0))]
    table = np.vstack(levels)
    strata = np.repeat([0, 1, 2], 60)
    n = table.shape[0]
    analytic = math.sqrt(sum((60 / n) ** 2 * np.var(t.mean(axis=1), ddof=1) / 60 for t in levels))
    stratified = stats.cluster_bootstrap(table, strata)
    assert stratified.se == pytest.approx(analytic * math.sqrt(59 / 60), rel=0.08)
    # Ignoring the design lets the level means' spread into the error: wider.
    assert stats.cluster_bootstrap(table).se > 1.5 * stratified.se


def test_missing_values_follow_the_protocol_mean_and_the_bootstrap_is_seeded():
    rng = np.random.default_rng(5)
    table = protocol(rng, worlds=30)
    table[rng.random(table.shape) < 0.2] = np.nan  # e.g. failures in a successes-only metric
    table[:, 4] = np.nan                            # an estimate without a value is left out
    expected = np.mean([np.nanmean(table[:, e]) for e in range(4)])
    a = stats.cluster_bootstrap(table, seed=7)
    assert a.mean == pytest.approx(expected)
    assert a == stats.cluster_bootstrap(table, seed=7)
    assert a.low != stats.cluster_bootstrap(table, seed=8).low
    assert a.low < a.mean < a.high


def test_degenerate_tables():
    assert stats.cluster_bootstrap(np.full((4, 3), np.nan)) == stats.Interval(None, None, None, None, 0)
    one = stats.cluster_bootstrap(np.array([[3.0, 3.0]]))
    assert (one.mean, one.low, one.worlds) == (3.0, None, 1)
    constant = stats.cluster_bootstrap(np.full((10, 5), 6.0))
    assert (constant.low, constant.high, constant.se) == (6.0, 6.0, 0.0)
    with pytest.raises(ValueError, match="2-D"):
        stats.cluster_bootstrap(np.zeros(5))
    with pytest.raises(ValueError, match="one label per world"):
        stats.cluster_bootstrap(np.zeros((5, 2)), [0, 1])


@pytest.mark.parametrize(("table", "identical"), [
    (np.tile(np.arange(6.0)[:, None], (1, 5)), True),
    (np.tile(np.arange(6.0)[:, None], (1, 5)) + np.eye(6, 5), False),
    (np.array([[1.0, np.nan], [2.0, 2.0]]), True),
    (np.ones((3, 1)), False),  # one estimate: nothing to compare
], ids=["deterministic", "one-cell-differs", "missing-ignored", "single-estimate"])
def test_identical_across_estimates(table, identical):
    assert stats.identical_across_estimates(table) is identical


def test_holm_against_a_hand_worked_example():
    # Sorted: 0.005 x4 = 0.02; 0.01 x3 = 0.03; 0.03 x2 = 0.06; 0.04 x1 = 0.04 -> running max 0.06.
    assert stats.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert stats.holm([None, 0.5, 0.2]) == [None, pytest.approx(0.5), pytest.approx(0.4)]
    assert stats.holm([0.9, 0.8]) == [1.0, 1.0]
    assert stats.holm([]) == []


def test_holm_rejects_what_the_step_down_procedure_rejects():
    rng = np.random.default_rng(6)
    for _ in range(50):
        p = list(rng.uniform(0, 0.1, size=8))
        order = np.argsort(p)
        rejected = set()
        for k, i in enumerate(order):  # Holm: reject while p_(k) <= alpha / (m - k), then stop
            if p[i] > 0.05 / (8 - k):
                break
            rejected.add(int(i))
        assert {i for i, q in enumerate(stats.holm(p)) if q <= 0.05} == rejected


def test_wilcoxon_against_scipy():
    d = np.array([1.5, -0.5, 2.0, 3.1, 0.7, -1.2, 2.2, 4.0, 0.3, 1.1])
    assert stats.wilcoxon_p(d) == pytest.approx(wilcoxon(d).pvalue)
    with_zeros = np.concatenate([d, np.zeros(4)])
    assert stats.wilcoxon_p(with_zeros) == pytest.approx(wilcoxon(d).pvalue)  # zeros dropped
    assert stats.wilcoxon_p(np.zeros(7)) == 1.0
    assert stats.wilcoxon_p(np.array([])) is None


def test_pairing_removes_the_shared_world_variance():
    rng = np.random.default_rng(7)
    base = protocol(rng, worlds=50, between=4.0)
    # One step worse on average, by an amount that varies by world, plus a little estimate noise.
    cond = base + 1.0 + rng.normal(0, 0.5, size=(50, 1)) + rng.normal(0, 0.2, size=base.shape)
    paired = stats.paired_comparison(cond, base)
    assert abs(paired.interval.mean - 1.0) < 3 * paired.interval.se
    assert paired.interval.excludes(0.0) and paired.p_value < 1e-6
    # Separately averaged, the worlds' spread swamps the shift: the two intervals overlap.
    a, b = stats.cluster_bootstrap(cond), stats.cluster_bootstrap(base)
    assert a.low < b.high
    same = stats.paired_comparison(base, base)
    assert same.identical and same.p_value == 1.0 and (same.interval.low, same.interval.high) == (0.0, 0.0)


def rows_of(condition: str, table: np.ndarray, levels: list[float], success: np.ndarray | None = None) -> list[dict]:
    """Episode rows from a worlds x estimates steps table; worlds are split evenly over the levels."""
    per = table.shape[0] // len(levels)
    out = []
    for w, e in itertools.product(range(table.shape[0]), range(table.shape[1])):
        ok = True if success is None else bool(success[w, e])
        steps = round(float(table[w, e]))
        out.append({"condition": condition, "estimate": e, "randomness": levels[w // per], "episode": w % per,
                    "world_seed": w, "success": ok, "steps": steps, "steps_all": steps if ok else 100,
                    "excess": steps % 3 if ok else None, "failure_reasons": {}, "planner_calls": 1,
                    "planner_failures": 0, "fallback_steps": 0, "resamples_adopted": 0, "plan_time_s": 0.0,
                    "model_time_s": 0.0, "wall_time_s": 0.0})
    return out


def test_every_mean_of_the_summary_carries_its_world_interval():
    rng = np.random.default_rng(8)
    steps = protocol(rng, worlds=40, mean=20.0, between=5.0)
    # Hard worlds fail in every estimate, a few more fail by chance.
    success = (rng.random((40, 1)) > 0.1) & (rng.random(steps.shape) > 0.03)
    summary = summarise(rows_of("c", steps, [0.0, 1.0], success) + rows_of("d", np.tile(steps[:, :1], 5),
                                                                           [0.0, 1.0]), 100)
    c = summary["c"]
    for scope in [c["overall"], *c["by_randomness"].values()]:
        for m in METRICS:
            cell = scope[m]
            assert cell["ci95"][0] <= cell["mean"] <= cell["ci95"][1], (m, cell)
            assert cell["se_worlds"] > 0
    assert c["overall"]["steps_all"]["worlds"] == 40 and c["by_randomness"][level_key(1.0)]["steps_all"]["worlds"] == 20
    # The SD across estimates stays what it was; the world SE is the larger one here.
    sd = c["overall"]["steps_all"]["sd"]
    assert c["overall"]["steps_all"]["se_worlds"] > sd / math.sqrt(5)
    assert c["identical_estimates"] is False
    assert summary["d"]["identical_estimates"] is True and summary["d"]["overall"]["steps_all"]["sd"] == 0.0


def test_the_paired_matrix_is_holm_adjusted_and_marked():
    rng = np.random.default_rng(9)
    base = protocol(rng, worlds=40, mean=20.0, between=5.0)
    rows = (rows_of("memory+astar", base, [0.0, 1.0]) + rows_of("worse", base + 3 + rng.normal(0, 1, base.shape),
                                                                   [0.0, 1.0])
            + rows_of("same", base + rng.normal(0, 1, base.shape), [0.0, 1.0]))
    assert choose_baseline(r["condition"] for r in rows) == "memory+astar"
    d = paired_differences(rows, "memory+astar")
    cells = [d[c][s][m] if s == "overall" else d[c]["by_randomness"][lv][m]
             for c in d for s, lv in [("overall", None), ("level", level_key(0.0)), ("level", level_key(1.0))]
             for m in ["steps_all"]]
    raw = [x["wilcoxon_p"] for x in cells]
    assert [x["holm_p"] for x in cells] == pytest.approx(stats.holm(raw))
    assert d["worse"]["overall"]["steps_all"]["distinguishable"] is True
    assert d["worse"]["overall"]["steps_all"]["ci95"][0] > 0
    assert d["same"]["overall"]["steps_all"]["distinguishable"] is False
    assert choose_baseline(["centre-prior+astar", "gan+astar"]) == "centre-prior+astar"
    assert choose_baseline(["gan+astar"]) is None
