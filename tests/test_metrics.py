"""Metrics and the five-estimate summary, against plain-Python oracles (statistics.stdev, loops)."""

from __future__ import annotations

import math
import random
import statistics

import pytest

from prism_plan.metrics.summary import (
    aggregate,
    estimate_metrics,
    level_key,
    mean_sd,
    solve_curve,
    summarise,
)

CAP = 100
LEVELS = (0.0, 0.5)


def _row(condition: str, estimate: int, level: float, success: bool, steps: int, shortest: int,
         **extra) -> dict:
    row = {"condition": condition, "estimate": estimate, "randomness": level, "success": success,
           "steps": steps, "steps_all": steps if success else CAP,
           "excess": steps - shortest if success else None,
           "failure_reasons": {}, "planner_calls": 0, "planner_failures": 0, "fallback_steps": 0,
           "resamples_adopted": 0, "plan_time_s": 0.0, "model_time_s": 0.0, "wall_time_s": 0.0}
    row.update(extra)
    return row


def _random_rows(seed: int, conditions=("a", "b"), estimates=(0, 1, 2), per_cell=7) -> list[dict]:
    rng = random.Random(seed)
    rows = []
    for condition in conditions:
        for estimate in estimates:
            for level in LEVELS:
                for _ in range(per_cell):
                    success = rng.random() < 0.7
                    shortest = rng.randint(1, 15)
                    steps = shortest + rng.randint(0, 30) if success else CAP
                    reasons = {"no-path": rng.randint(0, 3)} if rng.random() < 0.5 else {}
                    if rng.random() < 0.3:
                        reasons["invalid-path"] = rng.randint(1, 2)
                    rows.append(_row(condition, estimate, level, success, steps, shortest,
                                     failure_reasons=reasons, planner_calls=rng.randint(0, 40),
                                     planner_failures=rng.randint(0, 3), fallback_steps=rng.randint(0, steps),
                                     resamples_adopted=rng.randint(0, 4), plan_time_s=rng.random(),
                                     model_time_s=rng.random(), wall_time_s=rng.random()))
    return rows


def _oracle_estimate(rows: list[dict]) -> dict:
    wins = [r for r in rows if r["success"]]
    return {
        "success_rate": 100.0 * len(wins) / len(rows),
        "steps_all": sum(r["steps_all"] for r in rows) / len(rows),
        "steps_success": sum(r["steps"] for r in wins) / len(wins) if wins else None,
        "excess_path": sum(r["excess"] for r in wins) / len(wins) if wins else None,
        "episodes": len(rows),
    }


def _oracle_mean_sd(values: list) -> dict:
    vals = [v for v in values if v is not None]
    return {"mean": statistics.fmean(vals) if vals else None,
            "sd": statistics.stdev(vals) if len(vals) > 1 else None, "n": len(vals)}


def _close(got, expected) -> None:
    if expected is None:
        assert got is None
    else:
        assert got == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_estimate_metrics_count_failures_at_the_cap_and_successes_only_for_path_metrics():
    rows = [_row("c", 0, 0.0, True, 12, 10), _row("c", 0, 0.0, False, CAP, 8),
            _row("c", 0, 0.0, True, 20, 11), _row("c", 0, 0.0, False, CAP, 5)]
    assert estimate_metrics(rows) == {"success_rate": 50.0, "steps_all": (12 + 100 + 20 + 100) / 4,
                                      "steps_success": 16.0, "excess_path": (2 + 9) / 2, "episodes": 4}


def test_estimate_metrics_without_successes_or_rows():
    failed = estimate_metrics([_row("c", 0, 0.0, False, CAP, 4)])
    assert failed == {"success_rate": 0.0, "steps_all": 100.0, "steps_success": None,
                      "excess_path": None, "episodes": 1}
    assert estimate_metrics([]) == {"success_rate": None, "steps_all": None, "steps_success": None,
                                    "excess_path": None, "episodes": 0}


@pytest.mark.parametrize("values", [
    [1.0, 2.0, 3.0, 4.0], [96.0, 98.0, 97.0, 99.0, 95.0], [10.0, 10.0], [0.5, None, 2.5, float("nan"), 7.0],
], ids=["four", "five-estimates", "equal", "missing-and-nan"])
def test_mean_sd_is_the_mean_and_the_sample_sd(values):
    got = mean_sd(values)
    clean = [v for v in values if v is not None and not math.isnan(v)]
    assert got["n"] == len(clean)
    _close(got["mean"], statistics.fmean(clean))
    _close(got["sd"], statistics.stdev(clean))  # ddof 1, not the population SD


def test_mean_sd_of_one_value_has_no_sd_and_of_none_no_mean():
    assert mean_sd([3.5]) == {"mean": 3.5, "sd": None, "n": 1}
    assert mean_sd([]) == {"mean": None, "sd": None, "n": 0}
    assert mean_sd([None, float("nan")]) == {"mean": None, "sd": None, "n": 0}


def test_aggregate_summarises_each_metric_and_the_success_range():
    per = [{"success_rate": 90.0, "steps_all": 20.0, "steps_success": 15.0, "excess_path": 2.0},
           {"success_rate": 100.0, "steps_all": 18.0, "steps_success": 18.0, "excess_path": None},
           {"success_rate": 94.0, "steps_all": 30.0, "steps_success": 12.0, "excess_path": 4.0}]
    out = aggregate(per)
    for metric in ("success_rate", "steps_all", "steps_success", "excess_path"):
        expected = _oracle_mean_sd([e[metric] for e in per])
        assert out[metric]["n"] == expected["n"]
        _close(out[metric]["mean"], expected["mean"])
        _close(out[metric]["sd"], expected["sd"])
    assert out["success_range"] == [90.0, 100.0]
    empty = aggregate([{"success_rate": None, "steps_all": None, "steps_success": None, "excess_path": None}])
    assert empty["success_range"] is None


def test_solve_curve_is_the_fraction_solved_within_t_steps():
    rows = [_row("c", 0, 0.0, True, 3, 3), _row("c", 0, 0.0, True, 5, 2), _row("c", 0, 0.0, True, 5, 4),
            _row("c", 0, 0.0, False, CAP, 4), _row("c", 0, 0.0, True, 12, 4)]
    curve = solve_curve(rows, cap=10)
    assert len(curve) == 11
    assert curve == pytest.approx([sum(r["success"] and r["steps"] <= t for r in rows) / len(rows)
                                   for t in range(11)])
    assert curve[3] == pytest.approx(0.2) and curve[10] == pytest.approx(0.6)
    at_cap = solve_curve([_row("c", 0, 0.0, True, 4, 1), _row("c", 0, 0.0, True, 2, 1)], cap=4)
    assert at_cap == pytest.approx([0.0, 0.0, 0.5, 0.5, 1.0])  # a success on the last allowed step counts
    assert solve_curve([], cap=4) == [0.0] * 5


@pytest.mark.parametrize(("level", "key"), [(0.0, "0.0"), (0.25, "0.25"), (1, "1.0")], ids=str)
def test_level_key_is_the_float_repr(level, key):
    assert level_key(level) == key


def test_summarise_matches_an_independent_oracle():
    rows = _random_rows(seed=5)
    summary = summarise(rows, CAP)
    assert sorted(summary) == ["a", "b"]
    for condition, got in summary.items():
        mine = [r for r in rows if r["condition"] == condition]
        estimates = sorted({r["estimate"] for r in mine})
        per_estimate = [_oracle_estimate([r for r in mine if r["estimate"] == e]) for e in estimates]
        assert got["estimates"] == [dict(m, estimate=e) for e, m in zip(estimates, per_estimate)]
        for metric in ("success_rate", "steps_all", "steps_success", "excess_path"):
            expected = _oracle_mean_sd([m[metric] for m in per_estimate])
            _close(got["overall"][metric]["mean"], expected["mean"])
            _close(got["overall"][metric]["sd"], expected["sd"])
            for level in LEVELS:
                at = [_oracle_estimate([r for r in mine if r["estimate"] == e and r["randomness"] == level])
                      for e in estimates]
                expected = _oracle_mean_sd([m[metric] for m in at])
                assert got["estimates_by_randomness"][repr(level)] == at
                _close(got["by_randomness"][repr(level)][metric]["mean"], expected["mean"])
                _close(got["by_randomness"][repr(level)][metric]["sd"], expected["sd"])
        rates = [m["success_rate"] for m in per_estimate]
        assert got["overall"]["success_range"] == [min(rates), max(rates)]
        curves = [[sum(r["success"] and r["steps"] <= t for r in mine if r["estimate"] == e)
                   / sum(r["estimate"] == e for r in mine) for t in range(CAP + 1)] for e in estimates]
        for t in (0, 10, 17, 40, CAP):
            column = [c[t] for c in curves]
            assert got["solve_curve"]["mean"][t] == pytest.approx(statistics.fmean(column))
            assert got["solve_curve"]["sd"][t] == pytest.approx(statistics.stdev(column))
        diag = got["diagnostics"]
        reasons: dict[str, int] = {}
        for r in mine:
            for k, v in r["failure_reasons"].items():
                reasons[k] = reasons.get(k, 0) + v
        assert diag["failure_reasons"] == reasons and diag["episodes"] == len(mine)
        for key in ("planner_calls", "planner_failures", "resamples_adopted"):
            assert diag[key] == sum(r[key] for r in mine)
        for key in ("plan_time_s", "model_time_s", "wall_time_s"):
            assert diag[key] == pytest.approx(sum(r[key] for r in mine))
        assert diag["fallback_step_share"] == pytest.approx(sum(r["fallback_steps"] for r in mine)
                                                            / sum(r["steps"] for r in mine))


def test_summarise_of_one_estimate_has_no_sd_and_a_flat_zero_curve_sd():
    rows = _random_rows(seed=2, conditions=("only",), estimates=(4,), per_cell=3)
    got = summarise(rows, CAP)["only"]
    assert got["overall"]["success_rate"]["sd"] is None and got["overall"]["success_rate"]["n"] == 1
    assert got["solve_curve"]["sd"] == [0.0] * (CAP + 1)
    assert [e["estimate"] for e in got["estimates"]] == [4]


def test_fallback_share_of_zero_step_episodes_does_not_divide_by_zero():
    rows = [_row("z", 0, 0.0, False, 0, 3, fallback_steps=0)]
    assert summarise(rows, CAP)["z"]["diagnostics"]["fallback_step_share"] == 0.0


def test_two_estimates_get_a_sample_sd_of_the_solve_curve():
    rows = [_row("two", 0, 0.0, True, 1, 1), _row("two", 1, 0.0, False, CAP, 1)]
    curve = summarise(rows, 3)["two"]["solve_curve"]
    assert curve["mean"] == pytest.approx([0.0, 0.5, 0.5, 0.5])
    assert curve["sd"] == pytest.approx([0.0] + [statistics.stdev([1.0, 0.0])] * 3)
