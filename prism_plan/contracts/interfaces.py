"""The plug-in contracts: what a planner, a world model and a policy look like.

Plug-ins are discovered through entry points (see :mod:`prism_plan.contracts.registry`).
An entry point names a class or factory.  If the object has a classmethod
``from_context(context)`` the harness calls it with a :class:`PluginContext`
(the resolved configuration and the estimate index, e.g. which checkpoint to
load); otherwise it is called with no arguments.

Any built plug-in may carry a ``provenance`` dict (e.g. a checkpoint's name and
SHA-256): run folders record it per condition estimate, and ``compare`` refuses
to mix episodes made from different provenance (``--rerun-stale`` reruns them).

Every optional attribute or method a plug-in may define is declared in
:data:`HOOKS` with the value its absence means; the core reads them only
through :func:`hook`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from prism_plan.core.hypothesis import MapHypothesis, View
from prism_plan.core.paths import Path
from prism_plan.core.tiles import Cell, TraversalCosts
from prism_plan.contracts.sealing import seal

if TYPE_CHECKING:
    from prism_plan.runs.config import Config


@dataclass(frozen=True)
class PluginContext:
    """What a plug-in may use when it is built for one estimate of a run.

    ``config`` is the run's configuration with ``protocol.seed`` hidden
    (:func:`prism_plan.contracts.sealing.seal`): with the base seed a plug-in could regenerate
    every evaluation world.
    """

    config: Config
    #: 0-based estimate index: learned models load checkpoint ``estimate + 1``.
    estimate: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "config", seal(self.config))


@runtime_checkable
class Planner(Protocol):
    """A decision module that plans on a full tile map.  It must not modify ``tiles``.

    Return a :class:`~prism_plan.core.paths.Path`, a sequence of ``(row, col)`` from
    ``start`` to ``goal`` inclusive, or ``None`` when there is no path.  The
    harness validates every answer; an invalid one, an exception or an overrun
    of the time budget is a recorded planner failure and the agent explores.

    Optional (see :data:`HOOKS`): ``seed(seed)``, called at the start of every
    episode on the shared instance; ``for_episode(seed) -> planner``, called
    instead at every episode start, the returned object serving that episode
    only (for planners with per-episode state, e.g. an incremental search);
    ``uses_belief = True`` to be called at every step as
    ``plan(tiles, start, goal, costs, belief=MapHypothesis)`` with the whole
    overlaid belief (``goal`` is ``None`` unless the map holds exactly one goal
    cell), returning a path to whichever cell it heads for; ``accepts_changes =
    True`` to be called with ``changed=(r0, r1, c0, c1)``, the block outside which
    ``tiles`` equals its previous call's in the episode, or ``None`` when the
    harness cannot guarantee one (:mod:`prism_plan.core.changes`).
    """

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
             costs: TraversalCosts | None = None) -> Path | Sequence[Cell] | None: ...


@runtime_checkable
class WorldModel(Protocol):
    """Completes the agent's partial view into a full map hypothesis.

    All randomness must come from ``rng``.  A stochastic model sets
    ``stochastic = True``; the navigation loop then redraws it (backtrack
    resampling) when the agent revisits a cell.  The loop overlays the known
    memory cells on every hypothesis; a model that stands for an agent without
    memory sets ``overlay_source = "observation"`` to overlay the current view only.

    Optional: ``predict_batch(views, rngs) -> list[MapHypothesis]``, called by
    the lockstep engine once per step for all live episodes of a unit; entry
    ``i`` must equal ``predict(views[i], rngs[i])`` up to float rounding and
    draw from ``rngs[i]`` exactly as ``predict`` would.  A stochastic model whose
    ``predict_batch`` finishes each entry's draws before the next entry's (so a
    generator given k times in a row ends as after k ``predict`` calls) may say
    so with ``draws_in_order = True``: the engine then asks for a step's
    backtrack resamples in the step's one call.
    """

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis: ...


@runtime_checkable
class Policy(Protocol):
    """A learned decision module that picks a move from a (completed) map.

    ``world_model`` names the world model whose overlaid hypothesis it acts on;
    ``act`` returns an index into :data:`prism_plan.core.tiles.ACTIONS`.  Optional:
    ``world_model_estimate`` (a fixed world-model estimate), a classmethod
    ``prepare(config, estimates, echo)`` that ``compare`` calls first, e.g. to
    train missing checkpoints, and ``act_batch(hypotheses, views) -> list[int]``
    for the lockstep engine (entry ``i`` equals ``act(hypotheses[i], views[i])``).
    """

    world_model: str

    def act(self, hypothesis: np.ndarray, view: View) -> int: ...


#: Every optional plug-in attribute or method, with the value its absence means.
HOOKS: dict[str, Any] = {
    # any plug-in
    "name": None,                 # a display name (default: the class name)
    "provenance": None,           # dict: what the built object was made from (checkpoints)
    "from_context": None,         # classmethod(ctx) -> plug-in
    "supports_size": None,        # classmethod(config, height, width) -> bool, read on the entry-point
                                  # class before it is built; False: refused on H x W grids (absent: any size)
    "world_sources": None,        # ("generated", ...) the [world] sources it runs on (None: any source)
    "deterministic": True,        # the same seed gives the same output; False: it depends on wall-clock time
                                  # or threads (OMPL's anytime planners); prism_plan.testing then tolerates it
    "world_sources_note": None,
    "checkpoint_selections": None,  # () -> the shipped checkpoint sets a world model offers (prism-plan transfer)
    "check_selection": None,        # (selection, source, size) -> the folder it names; one error if none   # why only those sources (the refusal elsewhere quotes it)
    # world models
    "stochastic": False,          # redraw on a backtrack (the paper's resampling)
    "overlay_source": "memory",   # "observation": only the current view is evidence
    "predict_batch": None,        # (views, rngs) -> list[MapHypothesis]
    "draws_in_order": False,      # predict_batch draws entry by entry in list order (a generator
                                  # repeated k times = k predict calls): resamples join the step's call
    "oracle": False,              # knows the world generator (a ceiling, not a competitor)
    "table2_outputs": None,       # (views, rng) -> the model's own Table 2 predictions (the GAN's)
    "hypothesis_follows_evidence": False,  # its tiles change between steps only where the evidence changed
                                  # (memory-only); lets the harness give change hints (prism_plan.core.changes)
    # planners
    "seed": None,                 # (seed) at every episode start, on the shared instance
    "for_episode": None,          # (seed) -> a per-episode instance (world models too)
    "uses_belief": False,         # plan(..., belief=MapHypothesis) at every step
    "accepts_changes": False,     # plan(..., changed=(r0, r1, c0, c1) or None): the block outside which
                                  # the map equals the previous call's (prism_plan.core.changes)
    "connectivities": (4,),       # the grid connectivities it accepts (4 and/or 8; policies too)
    "warm_up": None,              # () compile or load kernels before any timed call
    # policies
    "world_model": "memory",      # the world model whose hypothesis the policy reads
    "world_model_estimate": None,  # a fixed world-model estimate (DQN+GAN: checkpoint 1)
    "prepare": None,              # classmethod(config, estimates, echo) before a run
    "act_batch": None,            # (hypotheses, views) -> list[int]
}


def hook(plugin: Any, name: str, default: Any = None) -> Any:
    """The plug-in's optional hook ``name`` (one of :data:`HOOKS`), or what its absence means."""
    if name not in HOOKS:
        raise KeyError(f"{name!r} is not a declared plug-in hook; declared: {', '.join(HOOKS)}")
    value = getattr(plugin, name, None)
    if value is None:
        return HOOKS[name] if default is None else default
    return value


def build_plugin(obj: Any, context: PluginContext) -> Any:
    """Instantiate a plug-in from its entry-point object."""
    from_context = hook(obj, "from_context")
    return from_context(context) if from_context is not None else obj()
