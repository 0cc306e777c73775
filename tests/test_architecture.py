"""The architecture is checked, not hoped for: import-linter's contracts (pyproject.toml) and no cycles."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from tests import import_graph

ROOT = Path(__file__).resolve().parents[1]


def test_import_linter_contracts_are_kept() -> None:
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.fail("lint-imports is missing: the test extra installs import-linter")
    done = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]


def test_no_import_cycles_among_the_projects_modules() -> None:
    """Function-level imports count; ``if TYPE_CHECKING:`` blocks do not (grimp's view)."""
    found = import_graph.cycles(import_graph.build())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_cycle_finder_finds_a_cycle() -> None:
    """The finder is not vacuous: a two-module cycle added to a real graph is reported."""
    graph = import_graph.build()
    graph.add_import(importer="prism_plan.core.tiles", imported="prism_plan.core.seeds")
    graph.add_import(importer="prism_plan.core.seeds", imported="prism_plan.core.tiles")
    assert ["prism_plan.core.seeds", "prism_plan.core.tiles"] in import_graph.cycles(graph)


def test_at_most_eight_modules_directly_in_the_package() -> None:
    direct = sorted(p.name for p in (ROOT / "prism_plan").glob("*.py"))
    assert len(direct) <= 8, direct
