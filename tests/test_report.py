"""The comparison report: tables, figures, escaping, the OMPL benchmark log, the command,
and the page in headless Chromium (Debian's ``chromium`` and ``chromium-driver``; the
test skips with the reason when they are missing)."""

from __future__ import annotations

import json
import os
import re
import shutil
import sqlite3
from html.parser import HTMLParser
from pathlib import Path

import pytest
from click.testing import CliRunner

from prism_plan.cli import main
from prism_plan.runs.config import load_config, to_dict
from prism_plan.metrics.summary import summarise
from prism_plan.reporting import LOG_NAME, write_report
from prism_plan.runs.folder import open_run, require_run
from prism_plan.runs.store import ResultsStore

EVIL = "<script>alert(1)</script>"
MATHTEXT = "odd$\\frac{na$me"


def _compare(out: Path) -> None:
    # Named plug-ins (not "every registered one"), so the test needs no trained checkpoints.
    result = CliRunner().invoke(main, ["compare", "--profile", "smoke", "--no-dqn", "--no-report",
                                       "--world-models", "memory,centre-prior", "--planners", "astar",
                                       "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> Path:
    """A smoke-profile run of the registered world models x planners, with its report."""
    out = tmp_path_factory.mktemp("report") / "smoke"
    _compare(out)
    write_report(out)
    return out


def _copy_rows(store: ResultsStore, rows: list[dict], condition: str) -> None:
    store.write_episodes([dict(r, condition=condition) for r in rows])


@pytest.fixture(scope="module")
def rich_run(smoke_run, tmp_path_factory) -> Path:
    """The smoke run plus stand-in rows for paper conditions, a plug-in with a hostile name,
    a world-model evaluation file and a GAN checkpoint sidecar, written straight into the store."""
    out = tmp_path_factory.mktemp("report") / "rich"
    out.mkdir()
    for name in ("results.sqlite", "config.toml", "run.json"):
        shutil.copy(smoke_run / name, out / name)
    ckpt = out / "ckpt"
    ckpt.mkdir()
    (ckpt / "seed-1.json").write_text(json.dumps(
        {"epochs": 3, "history": [{"epoch": i, "loss_g": 1.0 / i, "loss_d": 0.5} for i in range(1, 4)]}))
    store, config = require_run(out)
    cfg = to_dict(config)
    cfg["gan"]["checkpoint_dir"] = str(ckpt)
    store.set_meta("config", cfg)
    rows = list(store.episodes("memory+astar"))
    other = list(store.episodes("centre-prior+astar"))
    store.add_condition("gan+astar", "gan", "astar", "planner", None)
    _copy_rows(store, rows, "gan+astar")
    # What the GAN plug-in records at run time (prism_plan.files.checkpoint_provenance): the report
    # finds checkpoints and sidecars only through these records.
    record = {"family": "GAN generator", "checkpoint": str(ckpt / "seed-1.safetensors"),
              "sidecar": str(ckpt / "seed-1.json"), "sha256": "0" * 64, "epochs_done": 3}
    store.set_provenance("gan+astar", 0, "f" * 64, {"world_model": record, "decision": {}})
    store.add_condition("dqn-memory", "memory", "dqn-memory", "policy", None)
    _copy_rows(store, [dict(r, success=False, steps=100, steps_all=100, excess=None) for r in other],
               "dqn-memory")
    store.add_condition(EVIL, EVIL, "astar", "planner", None)
    _copy_rows(store, rows, EVIL)
    # '$' starts matplotlib mathtext; an unbalanced formula would fail the figures.
    store.add_condition(MATHTEXT, "memory", MATHTEXT, "planner", None)
    _copy_rows(store, other, MATHTEXT)
    store.close()
    (out / "worldmodel-eval.json").write_text(json.dumps({
        "checkpoints": {"gan-1": {"unknown_cell_accuracy": 0.7, "macro_iou": 0.3, "wall_precision": 0.75,
                                  "wall_recall": 0.76, "goal_top1": 0.25, "goal_error": 2.2, "brier": 0.6,
                                  "ece": 0.07}},
        "mean": {"unknown_cell_accuracy": 0.7, "macro_iou": 0.3},
        "sd": {"unknown_cell_accuracy": 0.01, "macro_iou": 0.01},
        "baselines": {"all-wall": {"unknown_cell_accuracy": 0.55}, "centre-goal": {"goal_top1": 0.04}},
    }))
    write_report(out)
    return out


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.images: list[str] = []
        self.scripts = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.images.append(a["src"])
        if tag == "script":
            self.scripts += 1


def _page(run: Path) -> tuple[str, _Page]:
    html = (run / "index.html").read_text(encoding="utf-8")
    parser = _Page()
    parser.feed(html)
    return html, parser


@pytest.mark.parametrize("section", ["table3-table", "comparisons-table", "table1-table", "diagnostics-table", "conditions-table",
                                     "fig2", "fig4", "fig5", "fig6", "heatmap", "command",
                                     "reproduce-command", "config"])
def test_the_smoke_report_has_every_section(smoke_run, section):
    _, page = _page(smoke_run)
    assert section in page.ids


def test_every_image_the_page_references_exists(smoke_run):
    _, page = _page(smoke_run)
    assert len(page.images) >= 7  # figures 2, 4, 5, 6, heat map, two example-episode figures
    for src in page.images:
        assert not src.startswith(("http:", "https:", "/")), src  # readable from disk, no server
        path = smoke_run / src
        assert path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", src


def test_without_dqn_the_page_says_why_figure_3_is_missing(smoke_run):
    html, _ = _page(smoke_run)
    assert "needs both conditions" in html and "DQN+memory (dqn-memory)" in html


def test_table_numbers_are_recomputed_from_the_database(smoke_run):
    html, _ = _page(smoke_run)
    store, config = require_run(smoke_run)
    summary = summarise(store.episodes(), config.navigation.max_steps)
    store.close()
    for cond, s in summary.items():
        m = s["overall"]["steps_all"]
        assert f"{m['mean']:.2f} ± {m['sd']:.2f}" in html, cond


def test_the_papers_values_stand_beside_ours(smoke_run):
    html, _ = _page(smoke_run)
    # Memory-only A*: Table 3 success 99.60 ± 0.22, Table 1 level 0.00 steps 10.14 ± 0.00.
    assert "<b>paper</b> 99.60 ± 0.22" in html
    assert "<b>paper</b> 10.14 ± 0.00" in html
    assert re.search(r"Δ [+-]\d+\.\d\d", html)


def test_a_hostile_plugin_name_is_text_not_markup(rich_run):
    html, page = _page(rich_run)
    assert EVIL not in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert page.scripts == 0
    assert MATHTEXT in html


def test_figure_3_is_drawn_with_its_fit_when_both_conditions_exist(rich_run):
    html, page = _page(rich_run)
    assert "fig3-difference.png" in page.images[1] or any("fig3" in s for s in page.images)
    assert re.search(r"Ours: slope <b>-?\d+\.\d\d</b> steps per randomness unit,\s+R² <b>", html)
    assert "slope -2.43" in html


def test_table_2_shows_our_evaluation_baselines_and_the_paper(rich_run):
    html, page = _page(rich_run)
    assert "table2-table" in page.ids
    table = html[html.index('id="table2-table"'):html.index("</table>", html.index('id="table2-table"'))]
    assert "70.00" in table  # 0.7 as a fraction shown in percent
    assert "baseline: all-wall" in table and "baseline: centre-goal" in table
    assert "paper: GAN Checkpoint 5" in table and "<b>paper</b> 71.70 ± 1.26" in table


def test_training_curves_come_from_the_checkpoint_sidecars(rich_run):
    html, page = _page(rich_run)
    assert any(s.startswith("figures/training-") for s in page.images)
    assert "seed-1.json" in html


@pytest.mark.parametrize("run_name", ["smoke_run", "rich_run"])
def test_the_benchmark_log_reads_back_with_ompl(run_name, request, tmp_path):
    tools = pytest.importorskip("ompl.tools")
    run = request.getfixturevalue(run_name)
    db = tmp_path / "bench.db"
    tools.readBenchmarkLog(str(db), [str(run / LOG_NAME)], False)
    con = sqlite3.connect(db)
    got = dict(con.execute("SELECT p.name, COUNT(*) FROM runs r JOIN plannerConfigs p ON p.id = r.plannerid "
                           "GROUP BY p.name").fetchall())
    columns = {row[1] for row in con.execute("PRAGMA table_info(runs)")}
    statuses = [row[0] for row in con.execute("SELECT description FROM enums WHERE name = 'status'")]
    solved = dict(con.execute("SELECT p.name, SUM(solved) FROM runs r JOIN plannerConfigs p "
                              "ON p.id = r.plannerid GROUP BY p.name").fetchall())
    name = con.execute("SELECT name FROM experiments").fetchone()[0]
    con.close()
    store, _ = require_run(run)
    expected = {c["condition"]: store.count(c["condition"]) for c in store.conditions()}
    successes = {c: sum(r["success"] for r in store.episodes(c)) for c in expected}
    store.close()
    assert got == expected
    assert solved == successes
    assert {"time", "solved", "status", "steps", "path_length"} <= columns
    assert statuses[0] == "reached goal"
    assert name == f"prism-plan_{run.name}"


def test_report_command_writes_the_page(smoke_run):
    result = CliRunner().invoke(main, ["report", str(smoke_run)])
    assert result.exit_code == 0, result.output
    assert result.output.strip().endswith("index.html")


@pytest.mark.parametrize("make", [lambda p: p / "missing", lambda p: p],
                         ids=["folder-does-not-exist", "folder-is-not-a-run"])
def test_report_command_refuses_what_is_not_a_run_folder(make, tmp_path):
    result = CliRunner().invoke(main, ["report", str(make(tmp_path))])
    assert result.exit_code == 2
    error_lines = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert len(error_lines) == 1 and ("does not exist" in error_lines[0] or "not a run folder" in error_lines[0])
    assert "Traceback" not in result.output


@pytest.mark.parametrize("values, shown", [
    ({"unknown_cell_accuracy": 0.7, "goal_top1": 0.005}, ("70.00", "0.50")),  # fractions -> percent
    ({"unknown_cell_accuracy": 70.0, "goal_top1": 0.5}, ("70.00", "0.50")),  # percent stays percent
], ids=["fractions", "percent"])
def test_table_2_reads_fractions_and_percentages(values, shown):
    from types import SimpleNamespace

    from prism_plan.reporting.tables import table2

    t = table2(SimpleNamespace(worldmodel_eval={"checkpoints": {"gan-1": values}, "mean": values, "sd": {}},
                               config=load_config("smoke")))
    cells = t["checkpoints"][0]["cells"]
    assert (cells[0], cells[4]) == shown


def _empty_run(tmp_path: Path, smoke_run: Path) -> Path:
    out = tmp_path / "empty"
    store = open_run(out, load_config("smoke"))
    store.add_condition("memory+astar", "memory", "astar", "planner", None)
    store.close()
    return out


def _run_without_run_json(tmp_path: Path, smoke_run: Path) -> Path:
    out = tmp_path / "bare"
    out.mkdir()
    shutil.copy(smoke_run / "results.sqlite", out / "results.sqlite")
    return out


def _one_estimate_run(tmp_path: Path, smoke_run: Path) -> Path:
    (tmp_path / "one.toml").write_text("[protocol]\nestimates = 1\n")
    out = tmp_path / "one"
    result = CliRunner().invoke(main, ["compare", "--profile", "smoke", "--config", str(tmp_path / "one.toml"),
                                       "--world-models", "memory", "--planners", "astar", "--no-dqn",
                                       "--no-report", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out


@pytest.mark.parametrize("make", [_empty_run, _run_without_run_json, _one_estimate_run],
                         ids=["no-episodes-yet", "no-run-json-or-config-toml", "one-estimate-no-sd"])
def test_unusual_run_folders_still_get_a_page(make, smoke_run, tmp_path):
    run = make(tmp_path, smoke_run)
    _, page = _page(write_report(run).parent)
    assert "table3-table" in page.ids
    for src in page.images:
        assert (run / src).is_file(), src
    assert (run / LOG_NAME).is_file()


# -- the page in a real browser ---------------------------------------------------

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="headless Chromium is not installed (apt-get install -y chromium chromium-driver)")


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium through chromedriver, keeping the page's console log."""
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-dev-shm-usage", "--window-size=1280,900"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    service = webdriver.ChromeService(executable_path=CHROMEDRIVER)
    try:
        driver = webdriver.Chrome(options=options, service=service)
    except Exception as exc:  # noqa: BLE001 - a broken install should say so, not error the suite
        pytest.skip(f"headless Chromium did not start: {str(exc).splitlines()[0]}")
    yield driver
    driver.quit()


@needs_chromium
def test_the_report_renders_in_headless_chromium(browser, rich_run, tmp_path):
    """Tables shown, every image decoded, no console errors; screenshot to $PRISM_REPORT_SCREENSHOT."""
    from selenium.webdriver.common.by import By

    browser.get((rich_run / "index.html").resolve().as_uri())
    assert browser.title.startswith("prism-plan report")

    for table_id in ("table3-table", "table1-table", "table2-table", "diagnostics-table"):
        table = browser.find_element(By.ID, table_id)
        assert table.is_displayed(), table_id
        assert len(table.find_elements(By.CSS_SELECTOR, "tbody tr")) >= 3, table_id

    images = browser.find_elements(By.TAG_NAME, "img")
    assert len(images) >= 8
    broken = [img.get_attribute("src") for img in images
              if not browser.execute_script("return arguments[0].complete && arguments[0].naturalWidth > 0",
                                            img)]
    assert broken == []

    # The hostile plug-in name is shown as text and ran nothing.
    assert EVIL in browser.find_element(By.ID, "table3-table").text
    assert browser.execute_script("return document.scripts.length") == 0

    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []

    height = browser.execute_script("return document.documentElement.scrollHeight")
    browser.set_window_size(1280, min(height + 100, 20000))
    shot = Path(os.environ.get("PRISM_REPORT_SCREENSHOT") or tmp_path / "report.png")
    shot.parent.mkdir(parents=True, exist_ok=True)
    assert browser.save_screenshot(str(shot))
    assert shot.stat().st_size > 10_000


# -- speed ------------------------------------------------------------------------

@pytest.mark.benchmark
def test_benchmark_report_of_a_paper_size_run(smoke_run, tmp_path):
    """write_report on 10 conditions x 5 estimates x 5 levels x 200 episodes (50,000 rows),
    against the baseline of reading those rows and summarising them (what compare does
    for summary.json), in the same process.  Run with: pytest -m benchmark -k report -s"""
    import time

    from prism_plan.core.seeds import world_seed

    out = tmp_path / "paper-size"
    out.mkdir()
    shutil.copy(smoke_run / "config.toml", out / "config.toml")
    shutil.copy(smoke_run / "run.json", out / "run.json")
    store, config = require_run(smoke_run)
    templates = {}
    for r in store.episodes():
        templates.setdefault((r["condition"], r["randomness"]), []).append(r)
    store.close()
    big = open_run(out, load_config("smoke", overrides={"protocol": {"estimates": 5, "episodes_per_level": 200}}))
    names = ["memory+astar", "centre-prior+astar"] + [f"wm{i}+astar" for i in range(8)]
    for k, name in enumerate(names):
        big.add_condition(name, name.split("+")[0], "astar", "planner", None)
        source = names[k % 2]
        rows = []
        for (cond, level), pool in templates.items():
            if cond != source:
                continue
            for estimate in range(5):
                for episode in range(200):
                    rows.append(dict(pool[episode % len(pool)], condition=name, estimate=estimate,
                                     episode=episode, world_seed=world_seed(0, level, episode)))
        big.write_episodes(rows)
    big.close()

    t0 = time.perf_counter()
    with ResultsStore.open_existing(out / "results.sqlite") as s:
        summarise(s.episodes(), config.navigation.max_steps)
    baseline = time.perf_counter() - t0
    t0 = time.perf_counter()
    write_report(out)
    report = time.perf_counter() - t0
    print(f"\nreport of 50,000 episodes: {report:.2f} s; read + summarise baseline {baseline:.2f} s; "
          f"ratio {report / baseline:.1f}")
    assert report / baseline < 15


def test_line_plots_of_a_big_matrix_keep_the_astar_pairings_and_policies():
    from types import SimpleNamespace

    from prism_plan.reporting.figures import MAX_LINES, figure_ids

    small = SimpleNamespace(ids=["memory+astar", "memory+ompl-prm", "dqn-memory"])
    assert figure_ids(small) == small.ids
    big_ids = [f"{w}+{p}" for w in ("gan", "memory", "no-memory") for p in ("astar", "ompl-a", "ompl-b", "ompl-c")]
    big = SimpleNamespace(ids=big_ids + ["dqn-memory"])
    kept = figure_ids(big)
    assert len(big.ids) > MAX_LINES
    assert kept == ["gan+astar", "memory+astar", "no-memory+astar", "dqn-memory"]


def test_gzip_log_replaces_the_plain_log_and_the_page_links_it(smoke_run, tmp_path):
    import gzip
    import shutil
    import stat

    run = tmp_path / smoke_run.name  # the log's experiment name is the folder's
    shutil.copytree(smoke_run, run)
    plain = (run / LOG_NAME).read_text()
    result = CliRunner().invoke(main, ["report", "--gzip-log", str(run)])
    assert result.exit_code == 0, result.output
    assert not (run / LOG_NAME).exists()
    assert gzip.decompress((run / f"{LOG_NAME}.gz").read_bytes()).decode() == plain
    assert f'href="{LOG_NAME}.gz"' in (run / "index.html").read_text()
    # Report files are readable like any file written with open() (not mkstemp's owner-only mode).
    assert (run / "index.html").stat().st_mode & stat.S_IRGRP or os.umask(os.umask(0)) & 0o040
    assert CliRunner().invoke(main, ["report", str(run)]).exit_code == 0
    assert (run / LOG_NAME).is_file() and not (run / f"{LOG_NAME}.gz").exists()


def _t2_metrics(acc: float, ce: float) -> dict:
    return {"unknown_cell_accuracy": acc, "macro_iou": 0.2, "wall_precision": 69.0, "wall_recall": 99.0,
            "goal_top1": 28.0, "goal_error": 2.1, "brier": 0.45, "ece": 0.01, "cross_entropy": ce}


def test_table_2_groups_every_world_model_and_says_how_far_each_is_from_the_ceiling(smoke_run, tmp_path):
    out = tmp_path / "t2"
    out.mkdir()
    for name in ("results.sqlite", "config.toml", "run.json"):
        shutil.copy(smoke_run / name, out / name)
    bins = {"edges": [i / 15 for i in range(16)], "count": [10] * 15, "predicted": [(i + 0.5) / 15 for i in range(15)],
            "observed": [(i + 0.5) / 15 for i in range(15)]}
    unet = {f"unet-{k}": _t2_metrics(68.0 + k / 10, 0.74) for k in (1, 2)}
    (out / "worldmodel-eval.json").write_text(json.dumps({
        "models": {"posterior": {"estimates": {"posterior": _t2_metrics(68.6, 0.7337)}, "oracle": True,
                                 "mean": _t2_metrics(68.6, 0.7337), "sd": {}},
                   "unet": {"estimates": unet, "oracle": False, "mean": _t2_metrics(68.15, 0.74),
                            "sd": {"unknown_cell_accuracy": 0.07}}},
        "reliability": {"posterior": bins, "unet": bins},
        "gaps": {"unet": {"cross_entropy_pct": 0.86, "brier_pct": 0.0, "unknown_cell_accuracy_points": -0.45}},
        "baselines": {"all-wall": _t2_metrics(68.26, 8.77)},
    }))
    write_report(out)
    html, page = _page(out)
    table = html[html.index('id="table2-table"'):html.index("</table>", html.index('id="table2-table"'))]
    assert "posterior (oracle: knows the generator; a Monte Carlo estimate of its posterior)" in table
    assert "ours: unet-2" in table and "68.15 ± 0.07" in table and "CE per unknown cell" in table
    assert "0.734" in table and "8.770" in table
    assert "unet: cross-entropy +0.9 % of the oracle" in html and "unknown-cell accuracy -0.45 points" in html
    assert "reliability" in page.ids and "figures/fig-reliability.png" in page.images
