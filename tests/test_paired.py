"""Paired differences to a baseline (prism_plan.reporting.paired) on hand-made rows with known answers."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from prism_plan.metrics.summary import level_key, summarise
from prism_plan.reporting.paired import PairingError, format_tables, main, paired_differences
from prism_plan.runs.store import DB_NAME, EpisodeRecord, ResultsStore

CAP = 100


def row(condition: str, estimate: int, randomness: float, episode: int, steps: int, success: bool = True,
        world_seed: int | None = None) -> dict:
    return {"condition": condition, "estimate": estimate, "randomness": randomness, "episode": episode,
            "world_seed": episode * 10 + int(randomness * 4) if world_seed is None else world_seed,
            "success": success, "steps_all": steps if success else CAP, "steps": steps,
            "excess": 0 if success else None, "failure_reasons": {}}


def known_rows() -> list[dict]:
    """Baseline B takes 10 + episode steps; A takes a shift of (estimate + 1) at r=0 and −2 at r=1.

    A fails episode 1 of estimate 1 at r=1 (steps_all = CAP = 100 against B's 11: +89 before the shift).
    """
    rows = []
    for e, r, ep in itertools.product((0, 1), (0.0, 1.0), (0, 1)):
        rows.append(row("B", e, r, ep, 10 + ep))
        shift = (e + 1) if r == 0.0 else -2
        fails = (e, r, ep) == (1, 1.0, 1)
        rows.append(row("A", e, r, ep, 10 + ep + shift, success=not fails))
    return rows


def test_known_differences_overall_and_per_level():
    d = paired_differences(known_rows(), "B")["A"]
    # r=0: +1 (estimate 0), +2 (estimate 1); r=1: -2 each, except estimate 1 episode 1: 100 - 11 = +89.
    e0 = np.mean([1, 1, -2, -2])
    e1 = np.mean([2, 2, -2, 89])
    assert d["overall"]["pairs"] == 8
    assert d["overall"]["steps_all"]["per_estimate"] == {0: pytest.approx(e0), 1: pytest.approx(e1)}
    assert d["overall"]["steps_all"]["mean"] == pytest.approx((e0 + e1) / 2)
    assert d["overall"]["steps_all"]["sd"] == pytest.approx(np.std([e0, e1], ddof=1))
    assert d["overall"]["success"]["per_estimate"] == {0: 0.0, 1: pytest.approx(-25.0)}
    r0, r1 = d["by_randomness"][level_key(0.0)], d["by_randomness"][level_key(1.0)]
    assert r0["steps_all"]["mean"] == pytest.approx(1.5)
    assert r0["steps_all"]["sd"] == pytest.approx(np.std([1, 2], ddof=1))
    assert r1["steps_all"]["per_estimate"] == {0: pytest.approx(-2.0), 1: pytest.approx((-2 + 89) / 2)}
    assert r1["success"]["mean"] == pytest.approx(-25.0)
    assert d["unpaired"] == 0


def test_baseline_against_itself_is_not_listed_and_a_copy_differs_by_zero():
    rows = known_rows() + [dict(r, condition="C") for r in known_rows() if r["condition"] == "B"]
    d = paired_differences(rows, "B")
    assert set(d) == {"A", "C"}
    assert d["C"]["overall"]["steps_all"]["mean"] == 0.0
    assert d["C"]["overall"]["steps_all"]["se_pairs"] == 0.0


def test_agrees_with_difference_of_summaries_when_every_episode_pairs():
    """Oracle: with complete pairs, the mean paired difference is the difference of the summary means."""
    rng = np.random.default_rng(3)
    rows = []
    for cond, e, r, ep in itertools.product(("A", "B"), range(3), (0.0, 0.5, 1.0), range(7)):
        success = bool(rng.random() < 0.9)
        rows.append(row(cond, e, r, ep, int(rng.integers(3, 30)), success=success))
    d = paired_differences(rows, "B")["A"]
    s = summarise([_record(r).as_row() for r in rows], CAP)
    for metric, summary_metric in (("steps_all", "steps_all"), ("success", "success_rate")):
        want = s["A"]["overall"][summary_metric]["mean"] - s["B"]["overall"][summary_metric]["mean"]
        assert d["overall"][metric]["mean"] == pytest.approx(want)
        for lv in ("0.0", "0.5", "1.0"):
            want = (s["A"]["by_randomness"][lv][summary_metric]["mean"]
                    - s["B"]["by_randomness"][lv][summary_metric]["mean"])
            assert d["by_randomness"][lv][metric]["mean"] == pytest.approx(want)


def test_unpaired_episodes_are_left_out_and_counted():
    rows = known_rows() + [row("A", 0, 0.0, 5, 99)]
    d = paired_differences(rows, "B")["A"]
    assert d["unpaired"] == 1
    assert d["overall"]["pairs"] == 8
    assert d["overall"]["steps_all"]["per_estimate"][0] == pytest.approx(np.mean([1, 1, -2, -2]))


@pytest.mark.parametrize("case", ["unknown baseline", "different worlds"])
def test_rows_that_cannot_be_paired_are_refused(case):
    rows = known_rows()
    if case == "different worlds":
        rows[1] = dict(rows[1], world_seed=12345)
    with pytest.raises(PairingError, match="no episodes here" if case == "unknown baseline" else "different worlds"):
        paired_differences(rows, "Z" if case == "unknown baseline" else "B")


def _record(r: dict) -> EpisodeRecord:
    return EpisodeRecord(condition=r["condition"], estimate=r["estimate"], randomness=r["randomness"],
                         episode=r["episode"], world_seed=r["world_seed"], agent_seed=0, success=r["success"],
                         steps=r["steps"], steps_all=r["steps_all"], shortest=1, excess=r["excess"],
                         planned_steps=r["steps"], fallback_steps=0, policy_steps=0, planner_calls=r["steps"],
                         planner_failures=0, failure_reasons={}, resamples_adopted=0, bumps=0,
                         terminated="goal" if r["success"] else "cap", plan_time_s=0.0, model_time_s=0.0,
                         wall_time_s=0.0, path=[[0, 0]])


def test_command_prints_tables_from_a_results_database(tmp_path, capsys):
    with ResultsStore(tmp_path / DB_NAME) as store:
        store.write_episodes([_record(r) for r in known_rows()])
    assert main([str(tmp_path), "--baseline", "B"]) == 0
    out = capsys.readouterr().out
    assert out == format_tables(paired_differences(known_rows(), "B"), "B") + "\n"
    assert "+11.125 ± 16.440" in out  # overall Δ steps: estimates -0.5 and +22.75 (see the first test)


@pytest.mark.parametrize("argv, message", [
    (["{tmp}/nowhere"], "no results database"),
    (["{tmp}", "--baseline", "nobody"], "baseline 'nobody' has no episodes here"),
], ids=["no database", "unknown baseline"])
def test_command_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    with ResultsStore(tmp_path / DB_NAME) as store:
        store.write_episodes([_record(r) for r in known_rows()])
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_command_pools_folders_and_refuses_conflicting_copies(tmp_path, capsys):
    """A second folder (here: condition A alone) pools with the first; a disagreeing copy is refused."""
    first, second, bad = tmp_path / "base", tmp_path / "more", tmp_path / "bad"
    for d in (first, second, bad):
        d.mkdir()
    rows = known_rows()
    with ResultsStore(first / DB_NAME) as store:
        store.write_episodes([_record(r) for r in rows if r["condition"] == "B"] + [_record(rows[1])])
    with ResultsStore(second / DB_NAME) as store:
        store.write_episodes([_record(r) for r in rows if r["condition"] == "A"])
    with ResultsStore(bad / DB_NAME) as store:
        store.write_episodes([_record(dict(rows[1], steps=rows[1]["steps"] + 1, steps_all=rows[1]["steps_all"] + 1))])
    assert main([str(first), str(second), "--baseline", "B"]) == 0
    assert capsys.readouterr().out == format_tables(paired_differences(rows, "B"), "B") + "\n"
    assert main([str(first), str(second), str(bad), "--baseline", "B"]) == 2
    assert "different outcomes" in capsys.readouterr().err


def test_complete_only_leaves_out_an_estimate_stopped_part_way():
    rows = [r for r in known_rows() if not (r["condition"] == "A" and r["estimate"] == 1 and r["randomness"] == 1.0)]
    d = paired_differences(rows, "B", complete_only=True)["A"]
    assert d["partial_estimates"] == [1]
    assert d["overall"]["steps_all"]["per_estimate"] == {0: pytest.approx(np.mean([1, 1, -2, -2]))}
    assert d["overall"]["pairs"] == 4 and d["unpaired"] == 2
    kept = paired_differences(rows, "B")["A"]
    assert kept["partial_estimates"] == [] and kept["overall"]["steps_all"]["per_estimate"][1] == pytest.approx(2.0)
