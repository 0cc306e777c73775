"""The ``posterior`` world model: the exact Bayesian belief of the generator (an oracle).

It conditions on what the agent knows - its memory, its start cell (the first
visit), the generator's :class:`~prism_plan.core.worlds.WorldConfig` and a uniform
prior over the protocol's randomness levels (the level is not told) - and
integrates over the latent level, goal and carved walk.  Given the walk the
cells are independent (:mod:`.likelihood`), so per-cell class probabilities and
the goal posterior are exact averages over weighted walks (:mod:`.smc`).  It
knows the generator, which a robot does not: it is the ceiling of a comparison,
not a competitor.  Sensing is assumed exact; LiDAR channels are not used.

``info`` of every hypothesis: ``ess`` (Kish effective sample size of the final
weights), ``ess_distinct`` (the same over distinct (goal, carved set) pairs, so
copies made by resampling count once; small when the posterior itself is
concentrated), ``ess_min`` (lowest ESS met while stepping), ``n_consistent``
(walks with non-zero weight), ``distinct``, ``resamples``, ``roulette_killed``,
``walk_steps``, ``truncated`` (walks dropped at the step cap), ``log_evidence``,
``level_posterior`` (``{level: probability}``), and ``fallback``: ``None``, or
why no walk could be weighted (then the belief is the goal prior with
independent cells, and ``fallbacks`` counts such calls on this instance).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import ndimage

from prism_plan.errors import UserError
from prism_plan.contracts.interfaces import MapHypothesis, PluginContext, View
from prism_plan.core.tiles import EMPTY, GOAL, NUM_CHANNELS, SLIPPERY, UNKNOWN, WALL
from prism_plan.core.worlds import WorldConfig
from worldmodels.posterior.config import PosteriorConfig
from worldmodels.posterior.likelihood import CellLaw, Evidence, class_marginals, read_evidence
from worldmodels.posterior.smc import WalkSample, run_smc
from worldmodels.posterior.walk import MAX_TABLE_CELLS, goal_prior, tables_for

PAPER_LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)
_CODES = np.array([EMPTY, WALL, SLIPPERY])


class PosteriorWorldModel:
    """Exact posterior over the generator's worlds given the agent's memory and start."""

    #: It knows the world generator: the report shows it as the ceiling, not as a competitor.
    oracle = True

    name = "posterior"
    stochastic = False
    #: A posterior over the generator's worlds: meaningless on a fixed map or another generator's worlds.
    world_sources = ("generated",)
    world_sources_note = ("it is the exact posterior over the paper's generator (its likelihood is that "
                          "generator's walk); no other source's worlds are in its support")

    def __init__(self, world: WorldConfig | None = None, levels: Sequence[float] = PAPER_LEVELS,
                 config: PosteriorConfig | None = None) -> None:
        self.world = world or WorldConfig()
        self.levels = tuple(float(x) for x in levels)
        if not self.levels:
            raise ValueError("the posterior needs at least one randomness level")
        self.config = config or PosteriorConfig()
        self.law = CellLaw.from_world(self.world)
        self._priors: dict[int, np.ndarray] = {}
        self.calls = 0
        self.fallbacks = 0

    @classmethod
    def from_context(cls, context: PluginContext) -> PosteriorWorldModel:
        """Built by the harness: the run's world config, randomness levels and ``[posterior]`` section."""
        cfg = context.config
        if cfg.sensors.noise_sd > 0:
            raise UserError(f"the posterior world model assumes exact sensing; sensors.noise_sd = "
                            f"{cfg.sensors.noise_sd!r}, accepted: 0")
        if cfg.world.size ** 2 > MAX_TABLE_CELLS:
            raise UserError(f"the posterior world model supports grids of up to {MAX_TABLE_CELLS} cells; "
                            f"world.size = {cfg.world.size}, accepted: up to {int(MAX_TABLE_CELLS ** 0.5)}")
        section = getattr(cfg, "section", None)
        post = section("posterior") if callable(section) else PosteriorConfig()
        return cls(cfg.world, cfg.protocol.randomness_levels, post)

    # -- the prior over goals -------------------------------------------------------------------

    def level_goal_prior(self, size: int) -> np.ndarray:
        """(L, N) ``P(goal | level)``."""
        if size not in self._priors:
            self._priors[size] = goal_prior(size, self.levels, self.world.goal_anywhere_at_full_randomness)
        return self._priors[size]

    def goal_candidates(self, evidence: Evidence, start: int, size: int) -> tuple[np.ndarray, np.ndarray]:
        """Goal cells the evidence allows and their prior weights (start excluded: P(start | goal) = 1/(N-1))."""
        prior = self.level_goal_prior(size).mean(0)
        labels, _ = ndimage.label(~evidence.wall.reshape(size, size))
        reachable = labels.reshape(-1) == labels.reshape(-1)[start]
        allowed = (prior > 0) & reachable
        if evidence.goal is not None:
            mask = np.zeros_like(allowed)
            mask[evidence.goal] = allowed[evidence.goal]
        else:
            mask = allowed & ~evidence.observed
        mask[start] = False
        cells = np.nonzero(mask)[0]
        return cells, prior[cells]

    # -- prediction -----------------------------------------------------------------------------

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis:
        """The posterior belief for one view; every random draw comes from ``rng``."""
        memory = np.asarray(view.memory)
        h, w = memory.shape
        if h != w:
            raise ValueError(f"the generator makes square worlds; got a {h}x{w} memory")
        start_cell = view.visits[0] if len(view.visits) else view.position
        start = int(start_cell[0]) * w + int(start_cell[1])
        evidence = read_evidence(memory, start, self.law)
        cells, weights = self.goal_candidates(evidence, start, h)
        self.calls += 1
        fallback = None
        walks: WalkSample | None = None
        if evidence.impossible:
            fallback = "the memory has probability 0 under the generator"
        elif not len(cells):
            fallback = "no goal cell is consistent with the memory"
        else:
            walks = run_smc(tables_for(self.world, h), evidence.codes, evidence.code_factor, start, cells,
                            weights, evidence.must_carve, self.config.walks, self.config.resample_threshold,
                            self.config.roulette, self.config.max_walk_steps, rng)
            if not walks.weights.any():
                fallback = "no sampled walk is consistent with the memory"
        n = h * w
        if fallback is None:
            carved = (walks.weights.astype(np.float32) @ walks.carved.view(np.uint8)).astype(np.float64)
            goal_p = np.bincount(walks.goal, weights=walks.weights, minlength=n)
        else:
            self.fallbacks += 1
            carved = np.zeros(n)
            goal_p = np.zeros(n)
            if len(cells):
                goal_p[cells] = weights / weights.sum()
        probs = self._probs(memory, carved, goal_p, start)
        tiles = self._tiles(memory, probs, goal_p)
        samples = self._samples(memory, walks, start, rng) if fallback is None else None
        info = self._info(walks, fallback, goal_p, h)
        return MapHypothesis(tiles=tiles, probs=probs, info=info, samples=samples)

    def predict_batch(self, views: Sequence[View], rngs: Sequence[np.random.Generator]) -> list[MapHypothesis]:
        """``predict`` per view with its own generator (entry i equals ``predict(views[i], rngs[i])``)."""
        return [self.predict(v, r) for v, r in zip(views, rngs, strict=True)]

    def _probs(self, memory: np.ndarray, carved: np.ndarray, goal_p: np.ndarray, start: int) -> np.ndarray:
        h, w = memory.shape
        four = class_marginals(carved, goal_p, self.law)
        probs = np.zeros((NUM_CHANNELS, h * w))
        probs[[EMPTY, WALL, SLIPPERY, GOAL]] = four
        flat = memory.reshape(-1)
        known = flat != UNKNOWN
        probs[:, known] = 0.0
        probs[flat[known], np.nonzero(known)[0]] = 1.0
        probs[:, start] = 0.0
        probs[EMPTY, start] = 1.0
        return probs.reshape(NUM_CHANNELS, h, w)

    def _tiles(self, memory: np.ndarray, probs: np.ndarray, goal_p: np.ndarray) -> np.ndarray:
        cls = _CODES[np.argmax(probs[[EMPTY, WALL, SLIPPERY]], axis=0)]
        if self.config.free_unknown:
            cls = np.where(cls == WALL, EMPTY, cls)
        tiles = np.where(memory != UNKNOWN, memory, cls)
        tiles[tiles == GOAL] = EMPTY
        if goal_p.any():
            tiles.reshape(-1)[int(np.argmax(goal_p))] = GOAL
        return tiles

    def _samples(self, memory: np.ndarray, walks: WalkSample, start: int,
                 rng: np.random.Generator) -> np.ndarray | None:
        k = self.config.samples
        if k == 0:
            return None
        h, w = memory.shape
        n = h * w
        cum = np.cumsum(walks.weights)
        pick = np.minimum(np.searchsorted(cum, rng.random(k) * cum[-1], side="right"), len(cum) - 1)
        carved = walks.carved[pick]
        u, v = rng.random((k, n)), rng.random((k, n))
        cfg = self.world
        on_walk = np.where(u < cfg.path_slippery_prob, SLIPPERY, EMPTY)
        opened = np.where(v < cfg.open_slippery_prob, SLIPPERY, EMPTY)
        off_walk = np.where(u < cfg.open_prob, opened, WALL)
        maps = np.where(carved, on_walk, off_walk)
        maps[:, start] = EMPTY
        maps[np.arange(k), walks.goal[pick]] = GOAL
        flat = memory.reshape(-1)
        known = flat != UNKNOWN
        maps[:, known] = flat[known]
        return maps.reshape(k, h, w)

    def _info(self, walks: WalkSample | None, fallback: str | None, goal_p: np.ndarray,
              size: int) -> dict[str, Any]:
        prior = self.level_goal_prior(size)
        share = np.divide(prior, prior.sum(0), out=np.zeros_like(prior), where=prior.sum(0) > 0)
        level_p = share @ goal_p
        info: dict[str, Any] = {
            "fallback": fallback, "fallbacks": self.fallbacks, "calls": self.calls,
            "level_posterior": {lv: float(p) for lv, p in zip(self.levels, level_p)},
        }
        if walks is not None:
            info |= {"ess": walks.ess, "ess_distinct": walks.ess_distinct, "ess_min": walks.ess_min,
                     "n_consistent": int(np.count_nonzero(walks.weights)), "distinct": walks.distinct,
                     "resamples": walks.resamples, "roulette_killed": walks.roulette_killed, "walk_steps": walks.steps,
                     "truncated": walks.truncated, "log_evidence": walks.log_evidence}
        else:
            info |= {"ess": 0.0, "n_consistent": 0}
        return info
