"""CONFIGURATION.md is the output of ``python -m prism_plan.runs.confdoc``: it cannot drift from the dataclasses."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, fields
from pathlib import Path
from typing import ClassVar

from prism_plan.runs import confdoc, config

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class _Small:
    """A section for the test.

    Only the first paragraph is shown.
    """

    RANGES: ClassVar[dict] = {"count": (1, 9)}
    PROFILES: ClassVar[dict] = {"smoke": {"count": 2}}

    count: int = 3
    """How many | of something."""
    #: Described by a comment block
    #: over two lines.
    rate: float = 0.5
    levels: tuple[float, ...] = (0.0, 1.0)
    label: str = "a"


@dataclass(frozen=True)
class _SmallChanged(_Small):
    """A section for the test.

    Only the first paragraph is shown.
    """

    count: int = 4
    """How many | of something."""


def test_committed_reference_is_current() -> None:
    committed = (ROOT / "CONFIGURATION.md").read_text(encoding="utf-8")
    assert committed == confdoc.render(), (
        "CONFIGURATION.md is out of date: run `python -m prism_plan.runs.confdoc > CONFIGURATION.md`")


def test_every_core_field_is_documented() -> None:
    text = confdoc.render()
    for name, cls in config.CORE_SECTIONS.items():
        assert f"## `[{name}]`" in text
        rows = {row.key: row for row in confdoc.section_fields(name, cls)}
        assert set(rows) == {f.name for f in fields(cls)}
        assert all(row.doc for row in rows.values()), f"[{name}] has a field without a docstring"
    assert "| `size` | `int` | `10` | [3, 256] |" in text
    assert "| `episodes_per_level` | `int` | `200` | [1, inf] | quick: `10`, smoke: `4` |" in text


def test_plugin_sections_are_included() -> None:
    text = confdoc.render()
    for name in ("gan", "dqn", "ompl", "belief", "posterior", "unet"):
        assert f"## `[{name}]`" in text
    assert "| `walks` | `int` | `4096` | [1, inf] | quick: `1024`, smoke: `256` |" in text


def test_a_small_section_renders_every_column() -> None:
    text = confdoc.render_section("small", _Small)
    assert text.startswith("## `[small]`\n\n`_Small`: A section for the test.\n")
    assert "Only the first paragraph" not in text
    assert "| `count` | `int` | `3` | [1, 9] | smoke: `2` | How many \\| of something. |" in text
    assert "| `rate` | `float` | `0.5` |  |  | Described by a comment block over two lines. |" in text
    assert "| `levels` | `tuple[float, ...]` | `[0.0, 1.0]` |" in text
    assert '| `label` | `str` | `"a"` |' in text


def test_a_changed_default_shows() -> None:
    before = confdoc.render_section("small", _Small)
    after = confdoc.render_section("small", _SmallChanged)
    assert "| `count` | `int` | `3` |" in before
    assert "| `count` | `int` | `4` |" in after and "| `count` | `int` | `3` |" not in after


def test_module_prints_the_reference() -> None:
    out = subprocess.run([sys.executable, "-m", "prism_plan.runs.confdoc"], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    assert out == confdoc.render()
