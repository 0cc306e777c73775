"""Planners on fully known maps as a library call (``prism-plan bench`` calls :func:`benchmark`) -> OUT/bench.json, .png, .html and a terminal table.

Generated worlds by default; ``--maps FILE.map`` runs a MovingAI map's
scenarios instead (:mod:`prism_plan.runs.mapbench`).
"""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import click

from prism_plan.errors import UserError

_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>prism-plan bench</title>
<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#eee}
td:first-child{text-align:left}</style></head><body>
<h1>Planner micro-benchmark</h1>
<p>Fully known worlds at randomness 1.0, seed {{ meta.seed }}; {{ meta.python }} on {{ meta.machine }};
{{ meta.elapsed_s|round(1) }} s. Latency is per query (all queries, successful or not);
cost ratio is the valid path's cost over the A* optimum.</p>
<img src="bench.png" alt="latency and cost ratio per planner and size" style="max-width:100%">
<h2>Planners</h2>
<table><tr><th>planner</th><th>size</th><th>worlds</th><th>success</th><th>no path</th><th>invalid</th>
<th>exception</th><th>median ms</th><th>p95 ms</th><th>cost / A* (mean)</th><th>max</th></tr>
{% for r in planners %}<tr><td>{{ r.planner }}</td><td>{{ r.size }}</td><td>{{ r.worlds }}</td>
<td>{{ '%.3f'|format(r.success) }}</td><td>{{ r['no-path'] }}</td><td>{{ r.invalid }}</td><td>{{ r.exception }}</td>
<td>{{ '%.3f'|format(r.median_ms) }}</td><td>{{ '%.3f'|format(r.p95_ms) }}</td>
<td>{{ '%.3f'|format(r.cost_ratio_mean) if r.cost_ratio_mean is not none else '-' }}</td>
<td>{{ '%.3f'|format(r.cost_ratio_max) if r.cost_ratio_max is not none else '-' }}</td></tr>
{% endfor %}</table>
{% if astar %}<h2>A* implementations (&micro;s per query)</h2>
<table><tr>{% for k in astar[0].keys() %}<th>{{ k }}</th>{% endfor %}</tr>
{% for r in astar %}<tr>{% for v in r.values() %}<td>{{ '%.2f'|format(v) if v is float else v }}</td>{% endfor %}</tr>
{% endfor %}</table>{% endif %}
<h2>Configuration</h2><pre>{{ meta.ompl }}</pre>
</body></html>
"""


_MAPS_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>prism-plan bench: maps</title>
<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#eee}
td:first-child{text-align:left}.bad{background:#fdd}</style></head><body>
<h1>Planners on MovingAI maps</h1>
<p>Fully known maps, {{ meta.connectivity }}-connected, seed {{ meta.seed }}; {{ meta.python }} on
{{ meta.machine }}; {{ meta.elapsed_s|round(1) }} s.  Time is per query (<code>plan()</code> alone);
cost ratio is a valid path's cost over the scenario's optimal length; a scenario is flagged when its
cost differs from the optimal length by more than {{ meta.tolerance }} or it got no valid path.</p>
<img src="bench.png" alt="time per query and cost ratio per planner and map" style="max-width:100%">
{% for m in maps %}<h2>{{ m.meta.map }} ({{ m.meta.scenarios }} scenarios from {{ m.meta.scen or 'random draws' }};
optimal lengths: {{ m.meta.optimal_from }})</h2>
<table><tr><th>planner</th><th>searched</th><th>valid</th><th>no path</th><th>invalid</th><th>exception</th>
<th>median ms</th><th>p95 ms</th><th>cost / optimal (mean)</th><th>max</th><th>flagged</th></tr>
{% for r in m.planners %}<tr{% if r.flagged %} class="bad"{% endif %}><td>{{ r.planner }}</td>
<td>{{ r.connectivity }}-conn.</td><td>{{ r.valid }}</td><td>{{ r['no-path'] }}</td><td>{{ r.invalid }}</td>
<td>{{ r.exception }}</td><td>{{ '%.3f'|format(r.median_ms) }}</td><td>{{ '%.3f'|format(r.p95_ms) }}</td>
<td>{{ '%.4f'|format(r.cost_ratio_mean) if r.cost_ratio_mean is not none else '-' }}</td>
<td>{{ '%.4f'|format(r.cost_ratio_max) if r.cost_ratio_max is not none else '-' }}</td><td>{{ r.flagged }}</td></tr>
{% endfor %}</table>
{% for r in m.planners if r.flagged %}<details><summary>{{ r.planner }}: {{ r.flagged }} flagged scenarios</summary>
<table><tr><th>#</th><th>bucket</th><th>start (row, col)</th><th>goal</th><th>optimal</th><th>cost</th><th>outcome</th></tr>
{% for q in r.scenarios if q.flagged %}<tr><td>{{ q.index }}</td><td>{{ q.bucket }}</td><td>{{ q.start }}</td>
<td>{{ q.goal }}</td><td>{{ '%.6f'|format(q.optimal) }}</td>
<td>{{ '%.6f'|format(q.cost) if q.cost is not none else '-' }}</td><td>{{ q.outcome }}</td></tr>
{% endfor %}</table></details>{% endfor %}{% endfor %}
</body></html>
"""

_MAP_COLUMNS = [("planner", "planner", ""), ("connectivity", "conn", "d"), ("queries", "queries", "d"),
                ("valid", "valid", "d"), ("no-path", "no path", "d"), ("invalid", "invalid", "d"),
                ("exception", "exception", "d"), ("median_ms", "median ms", ".3f"), ("p95_ms", "p95 ms", ".3f"),
                ("cost_ratio_mean", "cost/opt", ".4f"), ("cost_ratio_max", "max", ".4f"),
                ("flagged", "flagged", "d")]
_WORLD_COLUMNS = [("planner", "planner", ""), ("size", "size", "d"), ("worlds", "worlds", "d"),
                  ("success", "success", ".3f"), ("median_ms", "median ms", ".3f"), ("p95_ms", "p95 ms", ".3f"),
                  ("cost_ratio_mean", "cost/A*", ".3f"), ("cost_ratio_max", "max", ".3f")]


def _parse_ints(text: str, what: str) -> list[int]:
    try:
        values = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"{what} must be comma-separated integers, got {text!r}") from None
    if not values or any(v < 3 for v in values):
        raise UserError(f"{what} must be integers >= 3, got {text!r}")
    return values


def _bars(groups: list[tuple[str, list[dict[str, Any]]]], titles: tuple[str, str], path: Path) -> None:
    """Median time per query (log) and cost ratio per planner, one bar per group (size or map)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = sorted({r["planner"] for _, rows in groups for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    width = 0.8 / max(len(groups), 1)
    for k, (label, rows) in enumerate(groups):
        by = {r["planner"]: r for r in rows}
        xs = [i + k * width for i in range(len(names))]
        axes[0].bar(xs, [by[n]["median_ms"] if n in by else 0 for n in names], width, label=label)
        axes[1].bar(xs, [(by[n]["cost_ratio_mean"] or 0) if n in by else 0 for n in names], width)
    for ax, title in zip(axes, titles):
        ax.set_xticks([i + width * (len(groups) - 1) / 2 for i in range(len(names))], names, rotation=45,
                      ha="right")
        ax.set_title(title)
    axes[0].set_yscale("log")
    axes[1].set_ylim(0.9, None)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _figure(records: list[dict[str, Any]], path: Path) -> None:
    sizes = sorted({r["size"] for r in records})
    _bars([(f"{size}x{size}", [r for r in records if r["size"] == size]) for size in sizes],
          ("median latency per query (ms, log)", "path cost / A* optimum"), path)


def _maps_figure(maps: list[dict[str, Any]], path: Path) -> None:
    _bars([(m["meta"]["map"], m["planners"]) for m in maps],
          ("median time per query (ms, log)", "path cost / optimal length"), path)


def _run_maps(map_paths: Sequence[Path], scen_path: Path | None, connectivity: int, count: int,
              names: list[str], config: Any, seed: int, echo: Callable[..., None]) -> list[dict[str, Any]]:
    from prism_plan.runs import bench
    from prism_plan.runs import mapbench as maps_bench

    if scen_path is not None and len(map_paths) != 1:
        raise UserError(f"--scen goes with exactly one --maps, got {len(map_paths)} maps")
    inputs = [(p, *maps_bench.read_inputs(p, scen_path, count, seed, connectivity, config.costs))
              for p in map_paths]  # every file is checked before any planner runs
    maps = []
    for map_path, tiles, scen, scenarios in inputs:
        echo(f"{map_path.name}: {tiles.shape[1]}x{tiles.shape[0]}, {len(scenarios)} scenarios "
                   f"({scen.name if scen else 'drawn at random; optimal = A*'}), {connectivity}-connected")
        planners = maps_bench.bench_scenarios(tiles, scenarios, names, config, connectivity, seed, click.echo)
        maps.append({"meta": maps_bench.scenario_meta(map_path, scen, scenarios, connectivity, config.costs),
                     "planners": planners})
        echo("")
        echo(bench.format_table(planners, _MAP_COLUMNS))
        echo("")
    return maps


def _counts(text: str | int | Sequence[int]) -> list[int]:
    """``--worlds``: ``"200,50,20"``, one count, or a list of counts."""
    if isinstance(text, int):
        return [text]
    if not isinstance(text, str):
        return [int(x) for x in text]
    try:
        return [int(x) for x in text.split(",") if x.strip()] if text else []
    except ValueError:
        raise UserError(f"--worlds needs one positive count or one per size, got {text!r}") from None


def benchmark(out: str | Path = "runs/bench", *, planners: str | Sequence[str] | None = None,
              sizes: str = "10,32,64", worlds: str | int | Sequence[int] = "200,50,20", seed: int = 0,
              profile: str = "paper", config: str | Path | None = None, astar: bool = True,
              astar_only: bool = False, maps: Sequence[str | Path] = (), scen: str | Path | None = None,
              connectivity: int | str = 4, scenarios: int = 100, progress: bool = True) -> dict[str, Any]:
    """Benchmark planners on fully known maps; the dict OUT/bench.json holds (also .png and .html).

    Generated worlds (cost over A*, and A* against networkx/pathfinding) by
    default; with --maps, a MovingAI map's scenarios (cost over their optimal
    lengths, every disagreeing scenario flagged).
    """
    from dataclasses import asdict

    from jinja2 import Environment

    from prism_plan.runs import bench
    from prism_plan.contracts import registry
    from prism_plan.runs.config import load_config
    from prism_plan.api.parts import select_names

    echo = click.echo if progress else (lambda *args, **kwargs: None)
    planner_names, worlds_text, config_path, with_astar = planners, worlds, config, astar
    map_paths = tuple(Path(p) for p in maps)
    scen_path = Path(scen) if scen is not None else None
    scenario_count, out_dir = scenarios, Path(out)
    config = load_config(profile, config_path)
    # Without --planners, every planner that loads (as compare takes them): one that fails is skipped,
    # with a warning; a named planner must load.
    names = select_names("--planners", None, "planner") if not planner_names else []
    if planner_names:
        items = planner_names.split(",") if isinstance(planner_names, str) else list(planner_names)
        names = [n.strip() for n in items if n.strip()]
        for n in names:
            registry.resolve("planner", n)  # unknown names fail before any work
    t0 = time.perf_counter()
    meta: dict[str, Any] = {"seed": seed, "profile": profile, "python": platform.python_version(),
                            "machine": platform.machine()}
    if map_paths:
        maps = _run_maps(map_paths, scen_path, int(connectivity), scenario_count, names, config, seed, echo)
        meta.update(connectivity=int(connectivity), tolerance=maps[0]["meta"]["tolerance"],
                    elapsed_s=time.perf_counter() - t0)
        out_dir.mkdir(parents=True, exist_ok=True)
        result = {"meta": meta, "maps": maps}
        (out_dir / "bench.json").write_text(json.dumps(result, indent=2), encoding="utf-8")
        _maps_figure(maps, out_dir / "bench.png")
        page = Environment(autoescape=True).from_string(_MAPS_PAGE).render(meta=meta, maps=maps)
    else:
        size_list = _parse_ints(sizes, "--sizes")
        counts = _counts(worlds_text)
        if len(counts) == 1:
            counts *= len(size_list)
        if len(counts) != len(size_list) or any(c < 1 for c in counts):
            raise UserError(f"--worlds needs one positive count or one per size ({len(size_list)}), "
                            f"got {worlds_text!r}")
        worlds = dict(zip(size_list, counts))
        planners = [] if astar_only else bench.bench_planners(names, size_list, worlds, config, seed, echo)
        astar = bench.bench_astar(size_list, worlds, seed, progress=echo) if (with_astar or astar_only) else []
        meta.update(sizes=size_list, worlds=worlds, elapsed_s=time.perf_counter() - t0, ompl=asdict(config.ompl))
        out_dir.mkdir(parents=True, exist_ok=True)
        result = {"meta": meta, "planners": planners, "astar": astar}
        (out_dir / "bench.json").write_text(json.dumps(result, indent=2), encoding="utf-8")
        if planners:
            _figure(planners, out_dir / "bench.png")
            echo("")
            echo(bench.format_table(planners, _WORLD_COLUMNS))
            echo("")
        page = Environment(autoescape=True).from_string(_PAGE).render(
            meta={**meta, "ompl": json.dumps(meta["ompl"], indent=1)}, planners=planners, astar=astar)
    (out_dir / "bench.html").write_text(page, encoding="utf-8")
    echo(f"results: {out_dir / 'bench.json'}")
    echo(f"page:    {out_dir / 'bench.html'}")
    if (out_dir / "bench.png").is_file() and (map_paths or not astar_only):
        echo(f"figure:  {out_dir / 'bench.png'}")
    return result
