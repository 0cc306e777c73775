"""The checkpoints a run used, and their training curves from the JSON sidecars.

Everything here is read from the run folder: every condition estimate records
what its plug-ins were built from (:func:`prism_plan.files.checkpoint_provenance`:
a checkpoint family, the file, its sidecar and hash, the training budget).  The
report draws whatever numeric series the sidecars hold, so it keeps working while
sidecar formats grow, and it knows no plug-in by name.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from prism_plan.files import resolve_portable, sha256_file
from prism_plan.reporting.data import RunData
from prism_plan.reporting.figures import DPI, colours, save, text

X_KEYS = ("epoch", "episode", "iteration", "update")
#: Containers whose lists are curves even when short; other plain lists need MIN_PLAIN points.
CURVE_KEYS = ("history", "curve", "curves", "log", "losses")
MIN_PLAIN = 10
#: Sidecar sections that hold settings, not curves.
SETTING_KEYS = ("config", "settings", "gan", "dqn", "world", "sensors", "navigation", "costs", "protocol",
                "ompl", "by_budget")
#: Panels shown first when a sidecar has more series than MAX_PANELS.
PRIORITY = ("total", "loss", "return", "success", "adv", "d", "recon_unknown", "recon_known", "goal",
            "steps", "epsilon")
MAX_PANELS = 6
PANELS_PER_ROW = 3


def _package_dir(package: str) -> Path | None:
    try:
        module = __import__(package)
    except ImportError:
        return None
    return Path(module.__file__).parent if getattr(module, "__file__", None) else None


#: Packages whose folders the page names by package ("worldmodels/checkpoints/gan").
NAMED_PACKAGES = ("worldmodels", "planners", "prism_plan")


def shown_path(path: Path | str, run_dir: Path) -> str:
    """A path as the page shows it: never the machine's absolute path.

    Inside the run folder: relative to it; inside a shipped package: the
    package-relative name; elsewhere: relative to the run folder (``../..``).
    """
    import os

    path = Path(path)
    resolved = (run_dir / path).resolve() if not path.is_absolute() else path.resolve()
    run = run_dir.resolve()
    if resolved == run or run in resolved.parents:
        return resolved.relative_to(run).as_posix() or "."
    for package in NAMED_PACKAGES:
        base = _package_dir(package)
        if base is not None and (resolved == base.resolve() or base.resolve() in resolved.parents):
            return (Path(package) / resolved.relative_to(base.resolve())).as_posix()
    return Path(os.path.relpath(resolved, run)).as_posix()


def _records(run: RunData) -> list[tuple[str, int, dict[str, Any]]]:
    """(condition, estimate, checkpoint record) for every checkpoint a condition estimate recorded."""
    out = []
    for condition, per in run.provenance.items():
        for estimate, detail in per.items():
            for role in ("world_model", "decision"):
                part = detail.get(role) if isinstance(detail, dict) else None
                if isinstance(part, dict) and part.get("checkpoint"):
                    out.append((condition, int(estimate), part))
    return out


def _seed_label(checkpoint: str, fallback: int) -> int:
    """The checkpoint's number from its file name (``seed-3``, ``memory-seed-3``)."""
    found = re.search(r"seed-(\d+)", Path(checkpoint).name)
    return int(found.group(1)) if found else fallback


def used(run: RunData) -> list[dict[str, Any]]:
    """Per checkpoint family: the recorded files, their sizes on disk, and their sidecars."""
    families: dict[str, dict[str, Any]] = {}
    for condition, estimate, part in _records(run):
        fam = families.setdefault(part.get("family") or "checkpoints",
                                  {"checkpoints": {}, "conditions": [], "dir": None})
        if condition not in fam["conditions"]:
            fam["conditions"].append(condition)
        fam["checkpoints"].setdefault(part["checkpoint"], (part.get("sidecar"), estimate + 1))
    out = []
    for name, fam in families.items():
        files, sidecars, seeds = [], [], []
        directory = None
        for checkpoint, (sidecar, fallback) in sorted(fam["checkpoints"].items()):
            k = _seed_label(checkpoint, fallback)
            seeds.append(k)
            for stored in (checkpoint, sidecar):
                path = resolve_portable(stored) if stored else None
                if path is None:
                    continue
                directory = directory or path.parent
                if path.is_file():
                    files.append({"name": path.name, "bytes": path.stat().st_size})
                    if stored is sidecar:
                        sidecars.append((k, path))
        out.append({"name": name, "dir": shown_path(directory, run.run_dir) if directory else "–",
                    "seeds": sorted(set(seeds)), "conditions": fam["conditions"], "files": files,
                    "sidecars": sidecars})
    return out


def _numeric(values: list[Any]) -> np.ndarray | None:
    """Numbers, booleans (as 0/1) and missing values (NaN); None if that is not what the list holds."""
    if not all(v is None or isinstance(v, (int, float)) for v in values):
        return None
    arr = np.asarray([np.nan if v is None else float(v) for v in values], dtype=float)
    return arr if np.isfinite(arr).sum() >= 2 else None


def series(data: Any, prefix: str = "", depth: int = 0,
           in_curve: bool = False) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Numeric series in a sidecar: lists of numbers, lists of records, records of lists.

    Settings sections are skipped, and so are series that never change (e.g. a sample count).
    """
    found: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if not isinstance(data, dict) or depth > 2:
        return found
    # A sibling list named epoch/episode/... is the x axis of the other lists of its length.
    xs: dict[int, np.ndarray | None] = {}
    for k in reversed(X_KEYS):  # the first x key in X_KEYS order wins
        if isinstance(data.get(k), list):
            xs[len(data[k])] = _numeric(data[k])
    for key, value in data.items():
        if key in X_KEYS or key in SETTING_KEYS:
            continue
        name = f"{prefix}{key}"
        if isinstance(value, list) and len(value) >= 2:
            y = _numeric(value)
            if y is not None and (in_curve or len(value) >= MIN_PLAIN):
                x = xs.get(len(value))
                found[name] = (x if x is not None else np.arange(1, len(value) + 1, dtype=float), y)
            elif all(isinstance(v, dict) for v in value):
                xkey = next((k for k in X_KEYS if all(k in v for v in value)), None)
                x = _numeric([v[xkey] for v in value]) if xkey else None
                x = x if x is not None else np.arange(1, len(value) + 1, dtype=float)
                for f in value[0]:
                    if f == xkey:
                        continue
                    y = _numeric([v.get(f) for v in value])
                    if y is not None:
                        found[f"{prefix}{f}" if key in CURVE_KEYS else f"{name}.{f}"] = (x, y)
        elif isinstance(value, dict):
            curve = key in CURVE_KEYS
            found.update(series(value, prefix + ("" if curve else f"{name}."), depth + 1, in_curve or curve))
    # Sorted by x: parallel training environments finish their episodes out of order.
    ordered = {k: (x[np.argsort(x, kind="stable")], y[np.argsort(x, kind="stable")]) for k, (x, y) in found.items()}
    return {k: v for k, v in ordered.items() if np.nanmax(v[1]) > np.nanmin(v[1])}


def x_name(data: Any, depth: int = 0) -> str | None:
    """What a sidecar's curves are plotted against (its first x key: epoch, episode, ...)."""
    if not isinstance(data, dict) or depth > 2:
        return None
    for key in X_KEYS:
        value = data.get(key)
        if isinstance(value, list):
            return key
    for value in data.values():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            found = next((k for k in X_KEYS if all(k in v for v in value)), None)
            if found:
                return found
        elif isinstance(value, dict):
            found = x_name(value, depth + 1)
            if found:
                return found
    return None


def facts(data: Any) -> dict[str, str]:
    """A sidecar's scalar fields (budget, time, hashes...), whole, for the checkpoints table."""
    if not isinstance(data, dict):
        return {}
    return {k: str(v) for k, v in data.items() if isinstance(v, (str, int, float, bool))}


def fact_rows(seed_facts: dict[int, dict[str, str]]) -> list[dict[str, Any]]:
    """The checkpoints table transposed: one row per sidecar field, one value per seed.

    The seed is the column heading, so a sidecar's own "seed" field is left out when
    it only repeats it.
    """
    seeds = sorted(seed_facts)
    keys = list(dict.fromkeys(k for s in seeds for k in seed_facts[s]))
    rows = []
    for k in keys:
        values = [seed_facts[s].get(k, "–") for s in seeds]
        if k.lower() == "seed" and values == [str(s) for s in seeds]:
            continue
        rows.append({"field": k, "cells": values})
    return rows


def _smooth(y: np.ndarray) -> np.ndarray:
    """A trailing moving average over ~4 % of the curve, skipping missing values."""
    w = max(len(y) // 25, 1)
    if w == 1:
        return y
    ok = np.isfinite(y)
    num = np.convolve(np.where(ok, y, 0.0), np.ones(w), mode="valid")
    den = np.convolve(ok.astype(float), np.ones(w), mode="valid")
    with np.errstate(invalid="ignore", divide="ignore"):
        return num / den


def curves(run: RunData, out_dir: Path) -> list[dict[str, Any]]:
    """One figure per checkpoint family with sidecars: one panel per series, one line per seed."""
    out = []
    for i, fam in enumerate(used(run)):
        per_seed, seed_facts, x_names = {}, {}, []
        for k, path in fam["sidecars"]:
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError):
                continue
            per_seed[k] = series(data)
            seed_facts[k] = facts(data)
            x_names.append(x_name(data) or "step")
        xlabel = max(set(x_names), key=x_names.count) if x_names else "step"
        names = list(dict.fromkeys(n for s in per_seed.values() for n in s))
        names = sorted(names, key=lambda n: PRIORITY.index(n) if n in PRIORITY else len(PRIORITY))[:MAX_PANELS]
        entry = {"name": fam["name"], "file": None, "series": names, "family": fam,
                 "fact_seeds": sorted(seed_facts), "fact_rows": fact_rows(seed_facts),
                 "distributions": distributions(fam["sidecars"], run.config)}
        if names:
            cols = min(len(names), PANELS_PER_ROW)
            rows = (len(names) + cols - 1) // cols
            fig = Figure(figsize=(3.8 * cols, 2.8 * rows), dpi=DPI)
            FigureCanvasAgg(fig)
            # A fixed layout: constrained layout costs more than drawing these curves.
            height = 2.8 * rows
            fig.subplots_adjust(left=0.07, right=0.98, bottom=0.5 / height, top=1 - 0.3 / height,
                                wspace=0.28, hspace=0.45)
            for j, n in enumerate(names):
                ax = fig.add_subplot(rows, cols, j + 1)
                seeds = [(k, s[n]) for k, s in sorted(per_seed.items()) if n in s]
                binary = all(set(np.unique(y[np.isfinite(y)])) <= {0.0, 1.0} for _, (_, y) in seeds)
                palette = colours([str(k) for k, _ in seeds])
                for k, (x, y) in seeds:
                    colour = palette[str(k)]
                    if len(y) <= 100:
                        ax.plot(x, y, linewidth=0.9, color=colour, label=f"seed {k}")
                        continue
                    # A long raw series (per-episode returns, steps) is a noise band: drawn faint and thin
                    # under the moving average, fainter the more seeds overlap; a 0/1 series (success)
                    # only as its moving average, since its raw values are a solid block.
                    if not binary:
                        ax.plot(x, y, linewidth=0.3, alpha=max(0.03, 0.2 / len(seeds)), color=colour, zorder=1)
                    ys = _smooth(y)
                    ax.plot(x[len(x) - len(ys):], ys, color=colour, linewidth=1.4, label=f"seed {k}", zorder=3)
                long_binary = binary and any(len(y) > 100 for _, (_, y) in seeds)
                ax.set_title(text(n) + (" (moving average)" if long_binary else ""), fontsize=9)
                ax.set_xlabel(xlabel, fontsize=8)
                ax.tick_params(labelsize=8)
                ax.grid(alpha=0.3)
                if j == 0:
                    ax.legend(fontsize=7, frameon=False)
            entry["file"] = save(fig, out_dir, f"training-{i + 1:02d}.png", tight=False)
        out.append(entry)
    return out


def distributions(sidecars: list[tuple[int, Path]], config: Any) -> list[dict[str, Any]]:
    """Train against test distribution of a checkpoint family: one row per distinct training line."""
    from prism_plan.runs.checkpoint_worlds import in_distribution, tested_on, trained_on

    rows: dict[str, dict[str, Any]] = {}
    for k, path in sidecars:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            continue
        line = trained_on(data)
        row = rows.setdefault(line, {"train": line, "test": tested_on(config), "seeds": [],
                                     "in_distribution": in_distribution(data, config)})
        row["seeds"].append(k)
    return list(rows.values())


def _on_disk(part: dict[str, Any]) -> str:
    """Whether the checkpoint a stored record names still holds the same bytes on disk."""
    path = resolve_portable(part["checkpoint"])
    if path is None or not path.is_file():
        return "missing"
    return "same" if sha256_file(path) == part.get("sha256") else "differs"


def _trained(part: dict[str, Any]) -> str:
    for key, unit in (("epochs_done", "epochs"), ("episodes_done", "episodes"), ("steps_done", "steps")):
        if part.get(key) is not None:
            return f"{part[key]} {unit}"
    return "–"


def made_from(run: RunData) -> list[dict[str, Any]]:
    """The checkpoints this run's episodes were made from (recorded at run time), one row per file version."""
    groups: dict[tuple, dict[str, Any]] = {}
    for condition, _estimate, part in _records(run):
        name = Path(part["checkpoint"]).name
        sha = part.get("sha256") or ""
        if (name, sha) not in groups:  # hash the file on disk once per checkpoint version
            groups[(name, sha)] = {"checkpoint": name, "sha256": sha[:12], "trained": _trained(part),
                                   "conditions": set(), "on_disk": _on_disk(part)}
        groups[(name, sha)]["conditions"].add(condition)
    return [row | {"conditions": sorted(row["conditions"])} for _, row in sorted(groups.items())]
