"""The transfer table: every U-Net checkpoint selection on every test family (and real maps), paired.

    from prism_plan.api.transfer import transfer
    table = transfer("runs/transfer", checkpoints=["paper", "rooms"], families=["rooms", "maze"], size=32,
                     profile="quick")
    table.cells[0]["relative"]  # learned minus best no-learning mean steps, as a share of the latter

A learned model is worth something only where it learned the structure of the
worlds it meets; the table shows where it does.  Each **cell** (selection x test
worlds) is the learned condition -- ``unet`` with the best decision rule of
:data:`RULES` (lowest mean steps; or the one ``rule`` names) -- against the best
no-learning condition of :data:`BASELINE_MODELS` x :data:`BASELINE_RULES` on the
same episodes, paired (:func:`prism_plan.metrics.paired.paired_differences`).
Both are chosen on the episodes they are scored on, each side alike.

Every piece is a :func:`~prism_plan.api.comparisons.compare` run in a subfolder, so
an interrupted table resumes: ``OUT/<test>/baseline/`` holds the no-learning
conditions once per test worlds (they do not depend on the checkpoint), and
``OUT/<test>/<selection>/`` the learned ones.  Pairing across the two folders is
exact: a folder's worlds are a function of the protocol alone, and the pairing
checks every pair's world seed.  A selection is never tested on the worlds it
was trained on (:mod:`prism_plan.runs.checkpoint_worlds`).

Writes OUT/transfer.json, OUT/transfer.png (a heat map, numbers in the cells) and
OUT/transfer.html.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from prism_plan.api.parts import say

from prism_plan.reporting.transfer import TRANSFER_HTML

#: Decision rules the learned condition may use (the ones that plan on a belief, not on hard tiles).
RULES = ("astar-risk", "goal-commit")
#: The no-learning conditions: the memory map alone, and the centre prior, with every rule.
BASELINE_MODELS = ("memory", "centre-prior")
BASELINE_RULES = ("astar", "astar-risk", "goal-commit")
TRANSFER_JSON = "transfer.json"


@dataclass(frozen=True)
class Transfer:
    """A finished transfer table: its folder and cells (what OUT/transfer.json holds)."""

    out: Path
    cells: list[dict[str, Any]]
    meta: dict[str, Any]

    def cell(self, selection: str, test: str) -> dict[str, Any]:
        return next(c for c in self.cells if c["selection"] == selection and c["test"] == test)


@dataclass(frozen=True)
class TestWorlds:
    """One column of the table: a family at the table's size, or one MovingAI map with its scenarios."""

    name: str
    world: dict[str, Any]


def _tests(families: Sequence[str], maps: Sequence[str | os.PathLike], size: int, goal_known: bool) -> list[TestWorlds]:
    from prism_plan.core import families as fam
    from prism_plan.errors import UserError

    out = []
    for name in families:
        try:
            fam.family(name)
            fam.check_size(size)
        except ValueError as exc:
            raise UserError(f"transfer --families/--size: {exc}") from None
        out.append(TestWorlds(name, {"source": name, "size": size, "family_goal_known": goal_known}))
    for given in maps:
        path = Path(given)
        files = sorted(path.glob("*.map")) if path.is_dir() else [path]
        if not files or not all(f.is_file() and f.suffix == ".map" for f in files):
            raise UserError(f"transfer --maps {str(given)!r}: expected a MovingAI .map file or a folder of them")
        for f in files:
            scen = next((s for s in (f.with_name(f.name + ".scen"), f.with_suffix(".scen")) if s.is_file()), None)
            if scen is None:
                raise UserError(f"transfer --maps: {f} has no scenario file beside it ({f.name}.scen)")
            out.append(TestWorlds(f"map:{f.stem}", {"source": "movingai", "map": str(f.resolve()),
                                                    "scenarios": str(scen.resolve())}))
    if not out:
        raise UserError("transfer: no test worlds; name --families and/or --maps")
    return out


def _unet_hook(name: str) -> Any:
    """A hook of the registered ``unet`` world model (its checkpoint selections are its own concept)."""
    from prism_plan.contracts import registry
    from prism_plan.contracts.interfaces import hook

    found = hook(registry.load("worldmodel", "unet"), name)
    if found is None:
        raise registry.PluginError(f"world model 'unet' has no {name} hook; transfer needs it")
    return found


def default_selections(size: int) -> list[str]:
    """Every shipped selection, in the order the ``unet`` plug-in lists them (families, general, paper)."""
    return list(_unet_hook("checkpoint_selections")())


def _label(selection: str) -> str:
    path = Path(selection)
    return path.name if len(path.parts) > 1 or path.is_dir() else selection


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = {k: dict(v) for k, v in base.items()}
    for section, values in extra.items():
        out.setdefault(section, {}).update(values)
    return out


def transfer(out: str | os.PathLike, *, checkpoints: Sequence[str] | None = None,
             families: Sequence[str] | None = None, maps: Sequence[str | os.PathLike] = (), size: int = 32,
             profile: str = "paper", rule: str | None = None, config: dict[str, Any] | None = None,
             seed: int | None = None, workers: int | None = None, goal_known: bool = True,
             baseline_models: Sequence[str] = BASELINE_MODELS, baseline_rules: Sequence[str] = BASELINE_RULES,
             progress: bool = True) -> Transfer:
    """Run (or resume) every cell of the table into ``out`` and write its JSON, heat map and page.

    ``checkpoints`` are ``[unet] checkpoints`` selections (None: every shipped one);
    ``families`` the test families (None: all five); ``maps`` MovingAI .map files or
    folders of them (each with its .scen); ``rule`` fixes the learned decision rule
    (None: the best of :data:`RULES` per cell); ``config`` is a dict of overrides by
    section applied to every cell; ``goal_known`` gives the agent the goal cell on
    family worlds (as the family checkpoints were trained and MovingAI queries state it);
    ``baseline_models`` x ``baseline_rules`` are the no-learning conditions the best is chosen from.
    """
    from prism_plan.api.comparisons import compare
    from prism_plan.core.families import FAMILIES
    from prism_plan.errors import UserError
    from prism_plan.reporting.transfer import write_outputs
    resolve = _unet_hook("check_selection")

    out = Path(out)
    if rule is not None and rule not in RULES:
        raise UserError(f"transfer --rule {rule!r}; accepted: {', '.join(RULES)}")
    tests = _tests(list(FAMILIES) if families is None else list(families), maps, size, goal_known)
    selections = list(checkpoints) if checkpoints is not None else default_selections(size)
    if not selections:
        raise UserError("transfer: no checkpoint selection; name --checkpoints (paper, general, a family, a folder)")
    for s in selections:  # a missing selection is one error naming what exists, before any work
        resolve(s, tests[0].world["source"], size)
    if len({_label(s) for s in selections}) != len(selections):
        raise UserError(f"transfer --checkpoints {', '.join(selections)}: two selections share a folder name")
    rules = [rule] if rule else list(RULES)
    base_config = config or {}
    jobs = [(t, None) for t in tests] + [(t, s) for s in selections for t in tests]
    started, cells = time.time(), []
    took: dict[bool, list[float]] = {False: [], True: []}  # seconds per baseline / learned cell
    for i, (test, selection) in enumerate(jobs):
        what = f"{test.name} x {'no-learning baseline' if selection is None else _label(selection)}"
        if progress:
            say(f"transfer [{i + 1}/{len(jobs)}] {what} (elapsed {(time.time() - started) / 60:.1f} min"
                f"{_eta(took, jobs[i:])})")
        cell_started = time.time()
        overrides = _merge(base_config, {"world": test.world, **({"unet": {"checkpoints": selection}}
                                                                 if selection is not None else {})})
        if test.world["source"] == "movingai" or size != 10:  # a cap per scenario, or one step per cell
            overrides.setdefault("navigation", {}).setdefault("max_steps", 0)
        folder = out / test.name / ("baseline" if selection is None else _label(selection))
        compare(folder, profile=profile, config=overrides, seed=seed, workers=workers, dqn=False, report=False,
                progress=False,
                world_models=list(baseline_models) if selection is None else ["unet"],
                planners=list(baseline_rules) if selection is None else rules)
        took[selection is not None].append(time.time() - cell_started)
        if selection is not None:
            order = [f"{m}+{r}" for m in baseline_models for r in baseline_rules] + [f"unet+{r}" for r in rules]
            cells.append(cell(out / test.name / "baseline", folder, test.name, _label(selection), order))
    meta = {"profile": profile, "size": size, "goal_known": goal_known, "rules": rules,
            "baseline_conditions": [f"{m}+{r}" for m in baseline_models for r in baseline_rules],
            "selections": [_label(s) for s in selections], "tests": [t.name for t in tests],
            "wall_time_s": round(time.time() - started, 1)}
    table = Transfer(out, cells, meta)
    out.mkdir(parents=True, exist_ok=True)
    (out / TRANSFER_JSON).write_text(json.dumps({"meta": meta, "cells": cells}, indent=1), encoding="utf-8")
    write_outputs(out, table)
    if progress:
        say(f"transfer: {len(cells)} cells in {(time.time() - started) / 60:.1f} min -> {out / TRANSFER_HTML}")
    return table


def _eta(took: dict[bool, list[float]], remaining: Sequence[tuple[Any, Any]]) -> str:
    """", ETA x min" from the mean time of finished cells of each kind (learned cells cost more)."""
    seen = [t for ts in took.values() for t in ts]
    if not seen:
        return ""
    mean = {k: sum(ts) / len(ts) if ts else None for k, ts in took.items()}
    left = sum(mean[s is not None] or sum(seen) / len(seen) for _, s in remaining)
    if mean[True] is None and any(s is not None for _, s in remaining):
        return f", ETA at least {left / 60:.1f} min: learned cells, slower, not yet timed"
    return f", ETA {left / 60:.1f} min"


def _read(folder: Path) -> tuple[list[dict[str, Any]], dict[str, Any], Any]:
    """(episode rows, provenance, configuration) of a cell's run folder."""
    from prism_plan.runs.folder import require_run

    store, config = require_run(folder)
    try:
        return list(store.episodes()), store.all_provenance(), config
    finally:
        store.close()


def _mean(rows: list[dict[str, Any]], key: str) -> float:
    values = [100.0 * bool(r[key]) if key == "success" else float(r[key]) for r in rows]
    return sum(values) / len(values)


def cell(baseline_dir: Path, learned_dir: Path, test: str, selection: str,
         order: Sequence[str] = ()) -> dict[str, Any]:
    """One cell from the two folders' stores: best learned against best no-learning, paired.

    ``order`` lists the conditions in the order that breaks ties of mean steps (then by name).
    """
    from prism_plan.metrics.paired import paired_differences
    from prism_plan.runs.checkpoint_worlds import in_distribution, trained_on

    base_rows, _, _ = _read(baseline_dir)
    learned_rows, provenance, config = _read(learned_dir)
    by: dict[str, list[dict[str, Any]]] = {}
    for r in base_rows + learned_rows:
        by.setdefault(r["condition"], []).append(r)
    base_names = sorted({r["condition"] for r in base_rows})
    learned_names = sorted({r["condition"] for r in learned_rows})
    # Ties (common: with the goal given, the no-learning conditions often play identical episodes) go to
    # the first in the stated order, so memory+astar, the paper's control, wins them.
    rank = {c: i for i, c in enumerate(order)}
    best_base = min(base_names, key=lambda c: (_mean(by[c], "steps_all"), rank.get(c, len(rank)), c))
    best_learned = min(learned_names, key=lambda c: (_mean(by[c], "steps_all"), rank.get(c, len(rank)), c))
    diff = paired_differences(base_rows + learned_rows, best_base, [best_learned])[best_learned]["overall"]
    steps = diff["steps_all"]
    base_mean, learned_mean = _mean(by[best_base], "steps_all"), _mean(by[best_learned], "steps_all")
    lo, hi = steps.get("ci95") or (None, None)
    sidecar = _sidecar(provenance)
    return {"test": test, "selection": selection, "learned": best_learned, "baseline": best_base,
            "pairs": diff["pairs"], "learned_steps": learned_mean, "baseline_steps": base_mean,
            "difference": steps["mean"], "difference_ci95": [lo, hi],
            "relative": steps["mean"] / base_mean,
            "relative_ci95": [None if lo is None else lo / base_mean, None if hi is None else hi / base_mean],
            "learned_success": _mean(by[best_learned], "success"), "baseline_success": _mean(by[best_base], "success"),
            "wilcoxon_p": steps.get("wilcoxon_p"),
            "conditions": {c: {"steps": _mean(by[c], "steps_all"), "success": _mean(by[c], "success")}
                           for c in base_names + learned_names},
            "trained_on": trained_on(sidecar) if sidecar else "not recorded",
            "in_distribution": bool(sidecar) and in_distribution(sidecar, config)}


def _sidecar(provenance: dict[str, Any]) -> dict[str, Any] | None:
    """The sidecar of the first checkpoint the learned folder's episodes were made from."""
    from prism_plan.files import resolve_portable

    for per in provenance.values():
        for detail in per.values():
            side = (detail.get("world_model") or {}).get("sidecar")
            path = resolve_portable(side) if side else None
            if path is not None and path.is_file():
                return json.loads(path.read_text(encoding="utf-8"))
    return None


__all__ = ["BASELINE_MODELS", "BASELINE_RULES", "RULES", "Transfer", "cell", "default_selections", "transfer"]
