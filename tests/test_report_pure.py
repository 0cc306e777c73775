"""The report is a function of the run folder: the same folder gives the same page,
whatever the machine's load, and the page names no absolute path of the machine."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from prism_plan.reporting import episodes, write_report
from prism_plan.reporting.checkpoints import shown_path
from prism_plan.reporting.data import EXAMPLES_NAME, load_run
from prism_plan.reporting.report import GENERATED_MARK, shown_command, shown_config


@pytest.fixture(scope="module")
def run_dir(small_report_run) -> Path:
    return small_report_run


def _page_and_figures(run: Path) -> tuple[list[str], dict[str, str]]:
    html = (run / "index.html").read_text(encoding="utf-8").splitlines()
    figs = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((run / "figures").glob("*.png"))}
    return html, figs


def _busy(n: int) -> list[subprocess.Popen]:
    """n processes that keep a CPU busy each (a loaded machine)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def test_two_reports_of_one_folder_differ_only_in_the_generated_line(run_dir):
    first, first_figs = _page_and_figures(run_dir)
    load = _busy(1)
    try:
        write_report(run_dir)
    finally:
        for proc in load:
            proc.kill()
            proc.wait()
    second, second_figs = _page_and_figures(run_dir)
    assert len(first) == len(second)
    differing = [(a, b) for a, b in zip(first, second) if a != b]
    assert all(GENERATED_MARK in a and GENERATED_MARK in b for a, b in differing), differing
    assert sum(GENERATED_MARK in line for line in first) == 1
    assert first_figs == second_figs and any(n.startswith("episodes-") for n in first_figs)


def test_every_drawn_episode_is_recomputed_on_one_torch_thread(run_dir, monkeypatch, tmp_path):
    import torch

    seen = []
    real = episodes.retrace

    def spy(*args, **kwargs):
        seen.append(torch.get_num_threads())
        return real(*args, **kwargs)

    monkeypatch.setattr(episodes, "retrace", spy)
    before = torch.get_num_threads()
    torch.set_num_threads(3)
    try:
        drawn, _ = episodes.example_episodes(load_run(run_dir), tmp_path)
        after = torch.get_num_threads()
    finally:
        torch.set_num_threads(before)
    assert len(seen) == sum(len(d["episodes"]) for d in drawn) > 0
    assert set(seen) == {1}, seen
    assert after == 3  # the caller's setting is restored
    assert not [e["note"] for d in drawn for e in d["episodes"] if e["note"]]


def test_the_page_names_no_absolute_path_of_the_machine(run_dir):
    import prism_plan
    import worldmodels

    page = (run_dir / "index.html").read_text(encoding="utf-8")
    for path in (run_dir.resolve(), run_dir.resolve().parent, Path(prism_plan.__file__).parent.parent,
                 Path(worldmodels.__file__).parent, Path(sys.prefix)):
        assert str(path) not in page, path


def test_a_folder_without_its_database_gives_the_same_tables_and_pictures(run_dir, tmp_path):
    published = tmp_path / run_dir.name
    shutil.copytree(run_dir, published)
    (published / "results.sqlite").unlink()
    shutil.rmtree(published / "figures")
    write_report(published)
    with_db, with_db_figs = _page_and_figures(run_dir)
    without, without_figs = _page_and_figures(published)
    assert with_db_figs == without_figs
    def body(page: list[str]) -> list[str]:  # tables, figures, example episodes, diagnostics
        start = next(i for i, line in enumerate(page) if 'id="table3"' in line)
        return page[start:next(i for i, line in enumerate(page) if 'id="reproduce"' in line)]

    assert body(without) == body(with_db)
    assert (published / EXAMPLES_NAME).read_bytes() == (run_dir / EXAMPLES_NAME).read_bytes()


@pytest.mark.parametrize("command, shown", [
    ("prism-plan compare --profile paper --out /work/runs/paper-v2",
     "prism-plan compare --profile paper --out RUN_DIR"),
    ("prism-plan compare --config /home/me/exp/cfg.toml --out=/x/y",
     "prism-plan compare --config .../cfg.toml --out=RUN_DIR"),
    ("prism-plan compare --out runs/quick --profile quick",
     "prism-plan compare --out RUN_DIR --profile quick"),
], ids=["out-absolute", "config-absolute-and-out-equals", "out-relative"])
def test_the_recorded_command_is_shown_without_machine_paths(command, shown):
    assert shown_command(command) == shown


def test_absolute_paths_in_the_shown_configuration_are_made_relative(tmp_path):
    run = tmp_path / "runs" / "a"
    run.mkdir(parents=True)
    text = (f'[world]\nmap = "{tmp_path}/maps/rooms.map"\nsource = "movingai"\n'
            f'[unet]\ncheckpoint_dir = "{run}/ckpt"\n[gan]\ncheckpoint_dir = ""\n')
    shown = shown_config(text, run)
    assert str(tmp_path) not in shown
    assert 'map = "../../maps/rooms.map"' in shown and 'checkpoint_dir = "ckpt"' in shown
    assert 'source = "movingai"' in shown and 'checkpoint_dir = ""' in shown


def test_paths_are_shown_relative_to_the_run_folder_or_the_package(tmp_path):
    import worldmodels

    run = tmp_path / "runs" / "a"
    run.mkdir(parents=True)
    gan = Path(worldmodels.__file__).parent / "checkpoints" / "gan"
    assert shown_path(gan, run) == "worldmodels/checkpoints/gan"
    assert shown_path(run / "ckpt", run) == "ckpt"
    assert shown_path(tmp_path / "elsewhere" / "ckpt", run) == "../../elsewhere/ckpt"


def test_the_page_says_what_its_profile_measures_and_how_noisy_it_is(run_dir):
    import json
    import math
    import statistics

    page = (run_dir / "index.html").read_text(encoding="utf-8")
    summary = json.loads((run_dir / "summary.json").read_text())["conditions"]
    se = [s["overall"]["steps_all"]["sd"] / math.sqrt(s["overall"]["steps_all"]["n"]) for s in summary.values()]
    clustered = [s["overall"]["steps_all"]["se_worlds"] for s in summary.values()]
    assert "the smoke profile" in page
    text = " ".join(page.split())
    assert f"{statistics.median(clustered):.1f} all-episode steps for the median condition" in text
    assert f"points and {statistics.median(se):.1f} steps (median)" in text


def test_an_episode_whose_path_does_not_fit_its_world_draws_only_what_was_stored(run_dir, tmp_path):
    import json

    published = tmp_path / run_dir.name
    shutil.copytree(run_dir, published)
    (published / "results.sqlite").unlink()
    stored = json.loads((published / EXAMPLES_NAME).read_text())
    first = stored["episodes"][0]
    (r, c), rest = first["path"][0], first["path"][1:]
    first["path"] = [[r, c], [r + 2, c], *rest]  # two cells in one step: no legal move
    (published / EXAMPLES_NAME).write_text(json.dumps(stored))
    drawn, _ = episodes.example_episodes(load_run(published), tmp_path / "figures")
    notes = [e["note"] for d in drawn for e in d["episodes"]]
    assert "does not fit the regenerated world" in notes[0] and "not shown" in notes[0]
    assert not any(notes[1:])


def test_the_page_shows_world_intervals_deterministic_conditions_and_the_paired_baseline(run_dir):
    import json
    import re

    page = (run_dir / "index.html").read_text(encoding="utf-8")
    summary = json.loads((run_dir / "summary.json").read_text())
    cp = summary["conditions"]["centre-prior+astar"]
    assert cp["identical_estimates"] is True and cp["overall"]["steps_all"]["sd"] == 0.0
    assert summary["conditions"]["memory+astar"]["identical_estimates"] is False
    assert summary["intervals"]["unit"].startswith("the world") and "seed" in summary["intervals"]["ci95"]
    lo, hi = cp["overall"]["steps_all"]["ci95"]
    table3 = page[page.index('id="table3-table"'):page.index("</table>", page.index('id="table3-table"'))]
    assert f"[{lo:.2f}, {hi:.2f}]" in table3
    names = {re.search(r'<code class="cid[^"]*">([^<]+)</code>', cell).group(1): cell
             for cell in re.findall(r'<td class="name">(.*?)</td>', table3)}
    assert "deterministic" in names["centre-prior+astar"] and "deterministic" not in names["memory+astar"]
    assert summary["paired"]["baseline"] == "memory+astar"
    paired = page[page.index('id="paired-table"'):page.index("</table>", page.index('id="paired-table"'))]
    cell = summary["paired"]["conditions"]["centre-prior+astar"]["overall"]["steps_all"]
    assert f"[{cell['ci95'][0]:+.2f}, {cell['ci95'][1]:+.2f}]" in paired
    assert ("✓" in paired) == cell["distinguishable"]
