"""World models scored directly (Table 2) as a library call; ``prism-plan eval-worldmodel`` calls it.

Every listed world model is built once per estimate (``--seeds``; a model
with no checkpoint ``provenance`` that is not ``stochastic`` -- e.g. the
posterior oracle, the centre prior -- once; its Monte Carlo noise, if any, is
not an estimate-to-estimate SD) and scored on the same
snapshots by :mod:`prism_plan.metrics.wm_eval`.  worldmodel-eval.json holds
``models`` (per model: the estimates, mean, SD, whether it is an oracle),
``reliability`` (P(wall) bins per model, pooled over estimates), ``gaps`` (each
learned model against the oracle), the trivial-guess ``baselines``, the
paper's values and the configuration; when ``gan`` is listed its rows are also
under the original top-level ``checkpoints``/``mean``/``sd`` keys.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import click

from prism_plan.core.seeds import parse_seeds
from prism_plan.errors import UserError
from prism_plan.contracts.interfaces import hook
from prism_plan.metrics.summary import format_mean_sd

#: Metrics compared against the oracle: relative (%) for losses, absolute points for rates.
GAP_RELATIVE = ("cross_entropy", "brier")
GAP_ABSOLUTE = ("unknown_cell_accuracy", "goal_top1")


def _row(name: str, m: dict, sd: dict | None = None) -> str:
    def f(key: str, fmt: str) -> str:
        return format_mean_sd(m.get(key), sd.get(key) if sd else None, missing="-", sep="±", fmt=fmt)
    return (f"{name:<16} {f('unknown_cell_accuracy', '.2f'):>13} {f('macro_iou', '.3f'):>11} "
            f"{f('wall_precision', '.2f'):>12} {f('wall_recall', '.2f'):>12} {f('goal_top1', '.2f'):>12} "
            f"{f('goal_error', '.2f'):>10} {f('brier', '.3f'):>11} {f('ece', '.3f'):>11} "
            f"{f('cross_entropy', '.3f'):>11}")


def _with_checkpoints(cfg: Any, names: list[str], specs: tuple[str, ...]) -> Any:
    """``--checkpoints DIR`` (one model listed) or ``NAME=DIR``: that model's section's checkpoint_dir."""
    for spec in specs:
        name, _, directory = spec.rpartition("=")
        if not name:
            if len(names) != 1:
                raise UserError(f"--checkpoints {spec!r}: with several world models write NAME=DIR, "
                                f"e.g. {names[0]}={spec}")
            name = names[0]
        try:
            section = cfg.section(name)
        except ValueError:
            section = None
        if section is None or "checkpoint_dir" not in {f.name for f in fields(section)}:
            raise UserError(f"--checkpoints {spec!r}: world model {name!r} has no [{name}] checkpoint_dir setting")
        cfg = cfg.with_section(name, replace(section, checkpoint_dir=str(directory)))
    return cfg


def gaps(models: dict[str, dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Each probabilistic non-oracle model's mean against the (first) oracle's: % for CE and Brier,
    percentage points for accuracy and goal top-1."""
    oracle = next((m for m in models.values() if m.get("oracle")), None)
    if oracle is None:
        return {}
    out = {}
    for name, m in models.items():
        if m.get("oracle") or not m.get("has_probs", True):
            continue
        row = {}
        for k in GAP_RELATIVE:
            a, b = m["mean"].get(k), oracle["mean"].get(k)
            if isinstance(a, (int, float)) and isinstance(b, (int, float)) and b:
                row[f"{k}_pct"] = 100.0 * (a - b) / b
        for k in GAP_ABSOLUTE:
            a, b = m["mean"].get(k), oracle["mean"].get(k)
            if isinstance(a, (int, float)) and isinstance(b, (int, float)):
                row[f"{k}_points"] = a - b
        out[name] = row
    return out


def _source_worlds(cfg: Any, per_level: int) -> Any:
    """``world(level, i)`` of the run's world source, or None on the paper's generator (its own eval seeds).

    A family plays its test split (worlds no checkpoint trained on); a fixed map its scenarios
    or drawn pairs, of which a level must hold ``per_level``.
    """
    if cfg.world.source == "generated":
        return None
    from prism_plan.runs.worlds import world_source

    source = world_source(cfg)
    if getattr(source, "fixed_map", False):
        short = {lv: source.episode_count(lv) for lv in source.levels if source.episode_count(lv) < per_level}
        if short:
            fewest = min(short.values())
            raise UserError(f"--worlds asks {per_level} worlds per level, but level(s) "
                            f"{', '.join(f'{lv:.2f}' for lv in short)} of world.source = {cfg.world.source!r} hold "
                            f"only {fewest}; use --worlds {fewest * len(source.levels)} or fewer")
    return source.world


def evaluate_world_models(out: str | Path = "runs/worldmodel-eval", *, world_models: str | Sequence[str] = "gan",
                          checkpoints: Sequence[str] = (), seeds: str | Sequence[int] = "1-5", worlds: int = 1000, samples: int = 10,
                          profile: str = "paper", config: str | Path | None = None, threads: int = 1,
                          progress: bool = True) -> dict[str, Any]:
    """Evaluate world models directly; the dict ``OUT/worldmodel-eval.json`` holds (see the module doc).

    ``checkpoints`` are ``DIR`` (one model listed) or ``NAME=DIR``; ``seeds`` the
    estimates (``"1-5"``).  With ``progress`` it prints the rows as they come
    (stderr) and the table at the end (stdout), as the command does.
    """
    import torch

    from prism_plan.contracts import registry
    from prism_plan.runs.config import load_config, to_dict
    from prism_plan.contracts.interfaces import PluginContext, build_plugin
    from prism_plan.metrics.wm_eval import evaluate
    from prism_plan.metrics.worldmodel import PAPER, baselines, make_snapshots, pool_reliability, summarise

    echo = click.echo if progress else (lambda *args, **kwargs: None)
    torch.set_num_threads(threads)
    items = world_models.split(",") if isinstance(world_models, str) else list(world_models)
    names = [n.strip() for n in items if n.strip()]
    if not names or len(set(names)) != len(names):
        raise UserError(f"--world-models {world_models!r}: list each registered world model once, "
                        f"e.g. gan,unet; known: {', '.join(registry.names('worldmodel'))}")
    for name in names:
        registry.resolve("worldmodel", name)
    cfg = _with_checkpoints(load_config(profile, config), names, checkpoints)
    from prism_plan.runs.capabilities import refusal
    from prism_plan.runs.worlds import compares_to_paper

    if reasons := [reason for n in names if (reason := refusal("worldmodel", n, cfg))]:
        raise UserError("cannot evaluate on these worlds: " + "; ".join(reasons))
    levels = cfg.protocol.randomness_levels
    if worlds % len(levels):
        raise UserError(f"--worlds {worlds} must be a multiple of the {len(levels)} randomness levels")
    seed_list = parse_seeds(seeds if isinstance(seeds, str) else ",".join(map(str, seeds)))
    t0 = time.perf_counter()
    snaps = make_snapshots(worlds // len(levels), levels, cfg.protocol.seed, cfg.world, cfg.sensors,
                           draw=_source_worlds(cfg, worlds // len(levels)))
    paper_world = compares_to_paper(cfg)  # the paper's row is shown only beside the paper's worlds
    models: dict[str, dict[str, Any]] = {}
    reliability: dict[str, Any] = {}
    for name in names:
        obj = registry.load("worldmodel", name)
        per, bins, provenance, oracle = {}, [], {}, False
        per_model = list(seed_list)
        for seed in seed_list:
            if seed not in per_model:
                break
            model = build_plugin(obj, PluginContext(cfg, estimate=seed - 1))
            if seed == per_model[0] and not getattr(model, "provenance", None) \
                    and not getattr(model, "stochastic", False):
                per_model = per_model[:1]  # no checkpoints, no noise: one estimate says it all
            oracle = bool(hook(model, "oracle"))
            key = f"{name}-{seed}" if getattr(model, "provenance", None) or len(per_model) > 1 else name
            t1 = time.perf_counter()
            per[key], rel = evaluate(model, snaps, name, seed - 1, cfg.protocol.seed, samples)
            per[key]["eval_s"] = time.perf_counter() - t1
            meta = getattr(model, "meta", None) or {}
            for field_name in ("epochs_done", "steps_done"):
                if field_name in meta:
                    per[key][field_name] = meta[field_name]
            provenance[key] = getattr(model, "provenance", {}) or {}
            bins.append(rel)
            echo(_row(key, per[key]), err=True)
        mean, sd = summarise({k: {m: v for m, v in d.items() if m != "by_budget"} for k, d in per.items()})
        has_probs = all(d.get("has_probs") for d in per.values())
        models[name] = {"estimates": per, "mean": mean, "sd": sd, "oracle": oracle, "has_probs": has_probs,
                        "provenance": provenance}
        if has_probs:  # a hard guess has no probabilities to calibrate
            reliability[name] = pool_reliability(bins)
    result: dict[str, Any] = {}
    if "gan" in models:  # the layout older reports read
        result |= {"checkpoints": models["gan"]["estimates"], "mean": models["gan"]["mean"], "sd": models["gan"]["sd"]}
    result |= {"models": models, "reliability": reliability, "gaps": gaps(models), "baselines": baselines(snaps),
               "paper": PAPER if paper_world else {},
               "config": {"worlds": worlds, "samples": samples, "budgets": sorted(set(snaps.budget.tolist())),
                          "snapshots": len(snaps.memory), "world_models": names, "seeds": seed_list,
                          "profile": profile, "resolved": to_dict(cfg)}}
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "worldmodel-eval.json").write_text(json.dumps(result, indent=1), encoding="utf-8")
    echo(f"{'':<16} {'unk acc %':>13} {'macro IoU':>11} {'wall P %':>12} {'wall R %':>12} "
         f"{'goal top1 %':>12} {'goal err':>10} {'Brier':>11} {'ECE':>11} {'CE':>11}")
    for name, m in models.items():
        for key, row in m["estimates"].items():
            echo(_row(key, row))
        if len(m["estimates"]) > 1:
            echo(_row(f"{name} mean ± SD", m["mean"], m["sd"]))
    for name, m in result["baselines"].items():
        echo(_row(name, m))
    if paper_world:
        echo(_row("paper", PAPER))
    for name, g in result["gaps"].items():
        echo(f"{name} vs the oracle: " + ", ".join(f"{k} {v:+.2f}" for k, v in g.items()))
    echo(f"{len(snaps.memory)} snapshots, {time.perf_counter() - t0:.0f} s -> {out_dir / 'worldmodel-eval.json'}")
    return result
