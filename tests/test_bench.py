"""``prism-plan bench``: JSON structure, A*'s cost ratio exactly 1.0, figure and page, bad input."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from prism_plan.cli import main


@pytest.fixture(scope="module")
def bench_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    result = CliRunner().invoke(main, ["bench", "--out", str(out), "--sizes", "6,8", "--worlds", "5",
                                       "--planners", "astar,ompl-rrtconnect,ompl-rrtstar", "--seed", "3"])
    assert result.exit_code == 0, result.output
    return out, json.loads((out / "bench.json").read_text())


def test_json_structure(bench_run) -> None:
    _, data = bench_run
    assert set(data) == {"meta", "planners", "astar"}
    assert data["meta"]["sizes"] == [6, 8] and data["meta"]["seed"] == 3
    assert {(r["planner"], r["size"]) for r in data["planners"]} == {
        (p, s) for p in ("astar", "ompl-rrtconnect", "ompl-rrtstar") for s in (6, 8)}
    for r in data["planners"]:
        assert r["worlds"] == 5
        assert r["valid"] + r["no-path"] + r["invalid"] + r["exception"] == 5
        assert 0 <= r["median_ms"] <= r["p95_ms"] <= r["max_ms"]
        assert r["success"] == r["valid"] / 5


def test_astar_cost_ratio_is_exactly_one(bench_run) -> None:
    _, data = bench_run
    for r in data["planners"]:
        if r["planner"] == "astar":
            assert r["success"] == 1.0
            assert r["cost_ratio_mean"] == 1.0 and r["cost_ratio_max"] == 1.0
        else:
            assert r["cost_ratio_mean"] >= 1.0


def test_astar_comparison_rows(bench_run) -> None:
    _, data = bench_run
    assert [r["size"] for r in data["astar"]] == [6, 8]
    for r in data["astar"]:
        assert r["ours_us"] > 0
        for other in ("networkx", "pathfinding"):
            assert r[f"{other}_costs_match"] is True
            assert r[f"{other}_over_ours"] == pytest.approx(r[f"{other}_us"] / r["ours_us"])


def test_figure_and_escaped_page(bench_run) -> None:
    out, _ = bench_run
    assert (out / "bench.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = (out / "bench.html").read_text()
    assert "ompl-rrtconnect" in html and "<img src=\"bench.png\"" in html


@pytest.mark.parametrize("args,message", [
    (["--planners", "no-such-planner"], "unknown planner"),
    (["--sizes", "2"], "--sizes"),
    (["--sizes", "10,32", "--worlds", "1,2,3"], "--worlds"),
], ids=["unknown-planner", "tiny-size", "worlds-count-mismatch"])
def test_bad_input_is_a_one_line_error(tmp_path, args, message) -> None:
    result = CliRunner().invoke(main, ["bench", "--out", str(tmp_path), "--no-astar", *args])
    assert result.exit_code == 2
    assert message in result.output
