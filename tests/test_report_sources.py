"""The report adapts to its world source: the paper's furniture (dashed paper lines, Figure 3's published slope,
Table 2's paper rows and hint) appears only on the paper's worlds; a family run names its source and levels."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from prism_plan.cli import main
from prism_plan.reporting import paper_values as paper
from prism_plan.reporting import write_report

DATA = Path(__file__).parent / "data" / "movingai"
#: Sentences and numbers that belong to the paper's worlds only.
FURNITURE = ("Dashed lines with hollow markers", "the paper's\npublished Table 1 values",
             f"{paper.FIGURE3['slope']:.2f}", "71.70", "The paper's Table 2", "paper: GAN Checkpoint",
             "The paper's rows follow", "transcribed from its Tables")

EVAL = {"models": {"gan": {"estimates": {"gan-1": {"unknown_cell_accuracy": 70.0, "macro_iou": 0.3}},
                           "mean": {"unknown_cell_accuracy": 70.0, "macro_iou": 0.3}, "sd": {}, "oracle": False,
                           "has_probs": True}},
        "baselines": {"all-wall": {"unknown_cell_accuracy": 30.0}}}


def _run(tmp_path: Path, name: str, body: str, with_eval: bool) -> str:
    cfg = tmp_path / f"{name}.toml"
    cfg.write_text(body + "[protocol]\nestimates = 1\nepisodes_per_level = 1\n")
    out = tmp_path / name
    res = CliRunner().invoke(main, ["compare", "--config", str(cfg), "--no-dqn", "--no-report", "--world-models",
                                    "memory,centre-prior", "--planners", "astar", "--workers", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    if with_eval:
        (out / "worldmodel-eval.json").write_text(json.dumps(EVAL))
    write_report(out)
    return (out / "index.html").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def pages(tmp_path_factory) -> dict[str, str]:
    tmp = tmp_path_factory.mktemp("sources")
    maps = f'[world]\nsource = "movingai"\nmap = "{DATA / "tempt.map"}"\nscenarios = "{DATA / "tempt.scen"}"\n'
    return {(name, ev): _run(tmp, f"{name}-{ev}", body, ev) for name, body in (
        ("paper", ""), ("movingai", maps), ("drawn", f'[world]\nsource = "movingai"\nmap = "{DATA / "rooms.map"}"\n'),
        ("rooms", '[world]\nsource = "rooms"\nsize = 16\n')) for ev in (False, True)}


@pytest.mark.parametrize("source", ["movingai", "drawn", "rooms"])
@pytest.mark.parametrize("with_eval", [False, True], ids=["no-eval", "eval"])
def test_other_sources_carry_none_of_the_papers_furniture(pages, source, with_eval):
    html = pages[(source, with_eval)]
    for text in FURNITURE:
        assert text not in html, text
    assert "Every line is ours; the paper publishes no values" in html


@pytest.mark.parametrize("with_eval", [False, True], ids=["no-eval", "eval"])
def test_the_papers_worlds_keep_it(pages, with_eval):
    html = pages[("paper", with_eval)]
    assert "Dashed lines with hollow markers" in html and f"{paper.FIGURE3['slope']:.2f}" in html
    assert ("The paper's Table 2" in html) == with_eval and ("71.70" in html)


def test_a_family_run_names_its_source_and_its_levels(pages):
    html = pages[("rooms", False)]
    assert "<b>rooms</b> world source" in html and "must find the goal" in html
    assert "Levels are the source's own" in html and "0.00 = rooms per side 2" in html
    assert "goal-randomness level" not in html.replace("not the paper's goal-randomness levels", "")
    assert "Level 0.00: rooms per side 2" in html and "Goal randomness" not in html and "(randomness," not in html


def test_a_drawn_pairs_run_says_how_its_pairs_were_made(pages):
    html = pages[("drawn", False)]
    assert "start/goal pairs drawn on the map <code>rooms.map</code>" in html and "10 per bucket" in html
