"""Fast start: `prism-plan list` and every `--help` import no plug-in module, nor torch, numba or OMPL.

Each command runs in a fresh interpreter (a subprocess), which then reports the
modules it imported; a plug-in is imported only when a run (or ``list --check``)
needs it.  The time it takes is measured in tests/benchmarks/bench_startup.py.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from click.testing import CliRunner
from plugin_dist import make_plugin_dist

from prism_plan.contracts import registry
from prism_plan.cli import main

HEAVY = ("planners", "worldmodels", "torch", "numba", "ompl")

PROBE = """
import json, sys
from prism_plan.cli import main
try:
    main(sys.argv[1:], prog_name="prism-plan", standalone_mode=False)
except SystemExit:
    pass
print(json.dumps(sorted(m for m in sys.modules if m.split(".")[0] in {heavy})), file=sys.stderr)
"""


def imported_by(*args: str) -> list[str]:
    """The plug-in / heavy modules a fresh interpreter has imported after running ``prism-plan ARGS``."""
    res = subprocess.run([sys.executable, "-c", PROBE.format(heavy=set(HEAVY)), *args],
                         capture_output=True, text=True, timeout=300, check=False)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("args", [("list",), ("--help",), ("compare", "--help"), ("train", "--help"),
                                  ("eval-worldmodel", "--help"), ("bench", "--help"), ("scaling", "--help"), ("transfer", "--help"),
                                  ("report", "--help"), ("list", "--help")], ids=" ".join)
def test_listing_and_help_import_no_plugin(args):
    assert imported_by(*args) == []


def test_the_probe_sees_plugins_when_they_are_imported():
    # The same probe on `list --check` and `train gan --help`: these do import plug-ins.
    checked = imported_by("list", "--check")
    assert {"planners.astar", "worldmodels.gan.model", "torch"} <= set(checked)
    assert "worldmodels.gan.cli" in imported_by("train", "gan", "--help")


def test_a_broken_plugin_command_still_says_why_when_run(tmp_path, monkeypatch):
    site = make_plugin_dist(tmp_path / "site", "broken-cmd", "broken_cmd", "raise ImportError('needs libbar')\n",
                            {"prism_plan.commands": {"train.bar": "broken_cmd:command"}})
    monkeypatch.syspath_prepend(str(site))
    registry.clear_cache()
    from prism_plan import cli

    try:
        cli.train.lazy["bar"] = "train.bar"  # as _register finds it at start-up
        listing = CliRunner().invoke(main, ["train", "--help"])
        assert listing.exit_code == 0 and "broken_cmd:command" in listing.output
        run = CliRunner().invoke(main, ["train", "bar"])
        assert run.exit_code == 1 and "unavailable" in run.output and "needs libbar" in run.output
    finally:
        cli.train.lazy.pop("bar", None)
        cli.train.commands.pop("bar", None)
        registry.clear_cache()
