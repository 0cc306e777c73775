"""The paper's three learned-policy conditions as ``prism_plan.policies`` plug-ins.

- ``dqn-no-memory``: the state is the current field of view (one-hot) plus the
  position channel; trained as ``no-memory``.
- ``dqn-memory``: the state is the memory (one-hot) plus the position channel;
  trained as ``memory``.  Its world model is memory-only, so the overlaid map
  it receives is the memory itself.
- ``dqn-gan``: the memory-trained checkpoints fed the GAN's overlaid map, with
  GAN checkpoint 1 held fixed (``world_model_estimate = 0``), as in the paper.

Estimate ``e`` (0-based) loads checkpoint ``e + 1``.  Actions are greedy
(argmax Q) in fp32.

``act_batch`` picks exactly the actions ``act`` would: a batched forward
rounds differently from a single one (by ~1e-7 of the Q-values, measured), which
can flip an argmax only between near-equal Q-values, so a state whose best
Q-value leads the runner-up by no more than :data:`TIE_MARGIN` (relative) is
settled by the single-state forward ``act`` runs.  A cache maps a state to its
greedy action (a stuck agent revisits the same states); it holds only such
settled actions, and it lives for one unit: a call that sees an episode's first
step (``view.step == 0``: all of a lockstep unit's episodes start together, a
sequential episode alone) starts it afresh.  A row's actions are then computed
within its own unit, never served from states that an earlier unit of the
worker process met first.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from planners.dqn.checkpoints import (
    DEFAULT_DIR,
    checkpoint_path,
    load_checkpoint,
    read_sidecar,
    sidecar_path,
)
from planners.dqn.network import QNetwork, encode_state, encode_states
from prism_plan.files import checkpoint_provenance
from prism_plan.contracts.interfaces import PluginContext, View

#: A batched forward's greedy action stands when its Q-value leads the runner-up by more than this,
#: relative to max(1, max |Q|); batched and single forwards differ by < 4e-7 of it (measured on the
#: shipped checkpoints at batch sizes 7-400).  Closer calls are settled by the single forward.
TIE_MARGIN = 1e-4


def clear_actions(q: torch.Tensor) -> list[bool]:
    """For (B, 4) Q-values: whether each row's greedy action leads by more than :data:`TIE_MARGIN`."""
    top = torch.topk(q, 2, dim=1).values
    scale = q.abs().amax(dim=1).clamp(min=1.0)
    return ((top[:, 0] - top[:, 1]) > TIE_MARGIN * scale).tolist()


class DQNPolicy:
    """A greedy policy over a trained Q-network."""

    #: Which trained checkpoints this condition uses.
    checkpoint_input = "memory"
    #: The world model whose overlaid hypothesis ``act`` receives.
    world_model = "memory"
    #: A fixed world-model estimate, or None to follow the policy's estimate.
    world_model_estimate: int | None = None
    #: Whether the state is the current field of view instead of the overlaid map.
    uses_observation = False

    def __init__(self, net: QNetwork, meta: dict | None = None, cache_size: int = 4096,
                 path: str | Path | None = None) -> None:
        self.net = net.eval()
        self.meta = meta or {}
        #: What a run folder records for this policy's episodes (see harness.check_provenance).
        self.provenance = checkpoint_provenance(
            path, f"DQN ({self.checkpoint_input} input)", sha256=self.meta.get("weights_sha256"),
            episodes_done=self.meta.get("episodes_done")) if path is not None else {}
        # A stuck greedy agent revisits identical states; their actions are cached (exact), per unit.
        self._cache: OrderedDict[bytes, int] = OrderedDict()
        self._cache_size = cache_size

    @classmethod
    def from_context(cls, ctx: PluginContext) -> DQNPolicy:
        directory = Path(ctx.config.dqn.checkpoint_dir) if ctx.config.dqn.checkpoint_dir else DEFAULT_DIR
        path = checkpoint_path(directory, cls.checkpoint_input, ctx.estimate + 1)
        net, meta = load_checkpoint(path)
        return cls(net, meta, path=path)

    @classmethod
    def supports_size(cls, config, height: int, width: int) -> bool:
        """Square grids of the size checkpoint 1 was trained on (its sidecar's ``size``; the shipped
        ones: 10x10); a missing checkpoint is trained by ``prepare`` at ``world.size``."""
        directory = Path(config.dqn.checkpoint_dir) if config.dqn.checkpoint_dir else DEFAULT_DIR
        weights = checkpoint_path(directory, cls.checkpoint_input, 1)
        size = read_sidecar(weights).get("size", 10) if sidecar_path(weights).is_file() else config.world.size
        return height == width == size

    @classmethod
    def prepare(cls, config, estimates: int, echo) -> None:
        """Train this condition's missing checkpoints (``compare`` calls this before a run).

        Says which are missing and how long training them takes here first.
        """
        from planners.dqn.checkpoint_jobs import (
            estimate_training_seconds,
            missing_checkpoints,
            train_checkpoints,
        )

        seeds = list(range(1, estimates + 1))
        missing = missing_checkpoints(config, [cls.checkpoint_input], seeds)
        if not missing:
            return
        directory = Path(config.dqn.checkpoint_dir) if config.dqn.checkpoint_dir else DEFAULT_DIR
        seconds = estimate_training_seconds(config, len(missing), probe_s=1.0)
        names = ", ".join(f"{i}-seed-{s}" for i, s in missing)
        echo(f"{len(missing)} DQN checkpoint(s) missing in {directory} ({names}); training them here "
             f"({config.dqn.episodes} episodes each) takes about {seconds / 60:.0f} min; "
             "use --no-dqn to skip the DQN baselines")
        # Resumable, in a state folder of its own per training configuration.
        import hashlib
        import json
        from dataclasses import asdict

        key = hashlib.sha256(json.dumps([asdict(config.dqn), asdict(config.world), asdict(config.sensors),
                                         config.protocol.seed], sort_keys=True).encode()).hexdigest()[:12]
        train_checkpoints(config, [cls.checkpoint_input], seeds, only=missing, resume=True,
                          out_dir=directory, state_dir=Path("runs") / "dqn-states" / key)

    def state_tiles(self, hypothesis: np.ndarray, view: View) -> np.ndarray:
        return view.observation if self.uses_observation else hypothesis

    def _key(self, hypothesis: np.ndarray, view: View) -> tuple[np.ndarray, bytes]:
        tiles = np.asarray(self.state_tiles(hypothesis, view), dtype=np.int8)
        return tiles, tiles.tobytes() + bytes(int(x) for x in view.position)

    def _keys(self, hypotheses: Sequence[np.ndarray], views: Sequence[View]) -> tuple[np.ndarray, list[bytes]]:
        """(B, H, W) int8 states and their cache keys, as :meth:`_key` makes them one by one."""
        states = [self.state_tiles(h, v) for h, v in zip(hypotheses, views)]
        first = states[0]
        if not all(type(a) is np.ndarray and a.shape == first.shape for a in states):
            keyed = [self._key(h, v) for h, v in zip(hypotheses, views)]
            return np.stack([t for t, _ in keyed]), [k for _, k in keyed]
        tiles = np.stack(states).astype(np.int8, copy=False)
        raw, size = tiles.tobytes(), first.size
        positions = np.array([v.position for v in views], dtype=np.int64)
        if positions.shape != (len(views), 2) or positions.min() < 0 or positions.max() > 255:
            return tiles, [self._key(h, v)[1] for h, v in zip(hypotheses, views)]
        places = positions.astype(np.uint8).tobytes()  # bytes(int(x) for x in position), all at once
        return tiles, [raw[i * size:(i + 1) * size] + places[2 * i:2 * i + 2] for i in range(len(views))]

    def _remember(self, key: bytes, action: int) -> None:
        self._cache[key] = action
        if len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)

    def _new_unit(self, views: Sequence[View]) -> None:
        """Forget the cache when episodes start (see the module doc)."""
        if any(v.step == 0 for v in views):
            self._cache.clear()

    def act(self, hypothesis: np.ndarray, view: View) -> int:
        self._new_unit((view,))
        tiles, key = self._key(hypothesis, view)
        action = self._cache.get(key)
        if action is None:
            with torch.inference_mode():
                action = int(self.net(encode_state(tiles, view.position)).argmax(dim=1)[0])
            self._remember(key, action)
        return action

    def act_batch(self, hypotheses: Sequence[np.ndarray], views: Sequence[View]) -> list[int]:
        """``[act(h, v) for h, v in zip(hypotheses, views)]`` with one network forward for the uncached states.

        Near-ties of the batched forward are settled by the single forward (see the module docstring),
        so the actions are ``act``'s.
        """
        if len(hypotheses) != len(views):
            raise ValueError(f"act_batch: {len(hypotheses)} maps but {len(views)} views")
        if not hypotheses:
            return []
        self._new_unit(views)
        states, keys = self._keys(hypotheses, views)
        cache = self._cache
        actions: list[int | None] = [cache.get(key) for key in keys]
        todo: dict[bytes, int] = {}          # each distinct uncached state once, in first-seen order
        for i, key in enumerate(keys):
            if actions[i] is None and key not in todo:
                todo[key] = i
        if todo:
            rows = list(todo.values())
            tiles = torch.from_numpy(states[rows])
            positions = torch.tensor([views[i].position for i in rows], dtype=torch.int64)
            with torch.inference_mode():
                x = encode_states(tiles, positions)
                q = self.net(x)
                best = q.argmax(dim=1).tolist()
                for j, clear in enumerate(clear_actions(q)):
                    if not clear:  # a near-tie: the single forward act() runs decides
                        best[j] = int(self.net(x[j:j + 1].clone()).argmax(dim=1)[0])
            for key, action in zip(todo, best):
                self._remember(key, action)
            found = dict(zip(todo, best))
            actions = [found[key] if a is None else a for a, key in zip(actions, keys)]
        return actions  # type: ignore[return-value]


class DQNNoMemoryPolicy(DQNPolicy):
    """dqn-no-memory: current field of view + position (paper: DQN, no memory)."""

    checkpoint_input = "no-memory"
    uses_observation = True


class DQNMemoryPolicy(DQNPolicy):
    """dqn-memory: memory one-hot + position, 6 channels (paper: DQN with memory)."""

    checkpoint_input = "memory"


class DQNGANPolicy(DQNPolicy):
    """dqn-gan: memory checkpoints on the GAN's overlaid map, GAN checkpoint 1 fixed (paper)."""

    checkpoint_input = "memory"
    world_model = "gan"
    world_model_estimate = 0
