"""OMPL termination: the rates behind ``checks_per_ms`` and the quality of counts against time limits.

``rates``: under ``termination = "time"``, every planner's termination-condition evaluations (PRM,
PRM*: roadmap milestones) per CPU millisecond of the solving thread, over memory-only episodes on
10x10 (CPU time, so the machine's load does not bias the rate).  ``quality``: the same worlds under
``"time"`` and ``"iterations"``, paired: mean steps, success and CPU seconds per episode
(centre-prior world model: the planner is called at every step).  Figures: planners/ompl/README.md.

    python tests/benchmarks/bench_ompl_termination.py rates [--episodes 40] [--planners ompl-rrtstar,...]
    python tests/benchmarks/bench_ompl_termination.py quality [--episodes 100]
"""

from __future__ import annotations

import argparse
import json
import statistics as st
import time

import numpy as np
import ompl.base as ob

from planners import ompl as P
from planners.ompl import adapter
from planners.ompl_config import OMPLConfig
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.worlds import generate_world
from worldmodels.centre_prior import CentrePriorWorldModel
from worldmodels.memory_only import MemoryOnlyWorldModel

REGISTERED = ("ompl-rrtconnect", "ompl-kpiece1", "ompl-lbkpiece1", "ompl-rrtstar", "ompl-bitstar",
              "ompl-fmtstar", "ompl-prm", "ompl-prmstar")
LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


def _episodes(planner, n: int, model) -> list:
    rng = np.random.default_rng(2024)
    out = []
    for e in range(n):
        w = generate_world(10, LEVELS[e % 5], rng)
        out.append(run_episode(w, model(), planner.for_episode(e), e))
    return out


def rates(name: str, n: int) -> dict:
    """Evaluations (milestones) per CPU ms under the time limits (patches the adapter's ``ob``)."""
    cls = {c.name: c for c in P.ALL}[name]
    rounds: list[list] = []
    timed = ob.timedPlannerTerminationCondition

    def counting(seconds):
        r = [0, None, None]
        rounds.append(r)

        def f():
            t = time.thread_time()
            r[0] += 1
            r[1] = t if r[1] is None else r[1]
            r[2] = t
            return False
        return timed(seconds) if cls.threaded else ob.plannerOrTerminationCondition(
            timed(seconds), ob.PlannerTerminationCondition(f))

    shim = type("ob", (), {k: staticmethod(getattr(ob, k)) if callable(getattr(ob, k)) else getattr(ob, k)
                           for k in dir(ob) if not k.startswith("__")})
    shim.timedPlannerTerminationCondition = staticmethod(counting)
    solves: list[tuple[float, int]] = []
    original = adapter.OMPLPlanner._solve

    def solve(self):
        c0 = time.thread_time()
        status = original(self)
        solves.append((time.thread_time() - c0, self._planner.milestoneCount() if cls.threaded else 0))
        return status

    real_ob, adapter.ob, adapter.OMPLPlanner._solve = adapter.ob, shim, solve
    try:
        _episodes(cls(OMPLConfig(termination="time")), n, MemoryOnlyWorldModel)
    finally:
        adapter.ob, adapter.OMPLPlanner._solve = real_ob, original
    if cls.threaded:
        return {"planner": name, "milestones_per_cpu_ms": sum(m for _, m in solves) / sum(c for c, _ in solves) / 1e3,
                "milestones_median": st.median(m for _, m in solves), "queries": len(solves)}
    spans = [(r[0] - 1, r[2] - r[1]) for r in rounds if r[0] > 1]
    return {"planner": name, "checks_per_cpu_ms": sum(c for c, _ in spans) / sum(s for _, s in spans) / 1e3,
            "checks_per_round_median": st.median(r[0] for r in rounds), "queries": len(solves)}


def quality(name: str, n: int) -> dict:
    cls = {c.name: c for c in P.ALL}[name]
    out = {"planner": name, "episodes": n}
    for termination in ("time", "iterations"):
        c0 = time.process_time()
        runs = _episodes(cls(OMPLConfig(termination=termination)), n, CentrePriorWorldModel)
        out[termination] = {"mean_steps": st.mean(r.steps for r in runs),
                            "success": st.mean(float(r.success) for r in runs),
                            "cpu_s_per_episode": (time.process_time() - c0) / n}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("rates", "quality"))
    ap.add_argument("--episodes", type=int, default=None)
    ap.add_argument("--planners", default=",".join(REGISTERED))
    args = ap.parse_args()
    for name in args.planners.split(","):
        if args.what == "rates":
            print(json.dumps(rates(name, args.episodes or 40)), flush=True)
        else:
            print(json.dumps(quality(name, args.episodes or 100)), flush=True)


if __name__ == "__main__":
    main()
