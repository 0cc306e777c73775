"""Start/goal pairs drawn on MovingAI maps that come without a ``.scen``, in MovingAI's buckets.

A real map is often published without scenarios, or a user brings a folder of maps.
``[world] source = "movingai"`` with ``world.map`` set (a ``.map`` file or a folder of
them) and ``world.scenarios`` left empty plays pairs drawn here, the way MovingAI's
scenario files are made (Sturtevant 2012):

* **Lengths and buckets.**  A pair's ``optimal`` is its shortest length under the run's
  connectivity with MovingAI's move lengths (1 straight, √2 diagonal, no corner
  cutting; every passable cell costs 1, as MovingAI's lengths treat ``S`` like ``.``),
  and its bucket ``floor(optimal / 4)``, as in MovingAI scenario files (and
  ``tests/data/movingai/make_scenarios.py``).
* **Ten pairs per bucket**, as MovingAI files hold.  Each round draws a start, runs one
  shortest-path search from it and adds one goal, uniform among the cells of each
  bucket still short of ten, so a bucket's pairs have distinct starts.  Rounds stop
  when every bucket met so far is full, after :data:`IDLE_ROUNDS` rounds in a row that
  add nothing, or after :data:`MAX_ROUNDS`; the longest buckets, reachable from few
  starts, may hold fewer.  Every pair is joined (its goal
  was reached by the search) and has start != goal; no pair repeats.
* **Splits.**  Each map's free cells are split once, by a fixed permutation of the map
  (independent of any seed), into two halves: ``test`` pairs start in one half and
  ``tune`` pairs in the other, so the two splits never share a pair.  Goals may lie
  anywhere.  Which pairs are drawn follows from ``protocol.seed``, the split and the
  map's file name alone.
* **A folder** plays its ``*.map`` files in name order; they must share one shape
  (the run's grid).  Its pairs interleave the maps: the first pair of every map, then
  the second, and so on, so a level capped by ``protocol.episodes_per_level`` samples
  every map.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from prism_plan.core.connectivity import MOVES, SQRT2
from prism_plan.core.movingai import Scenario, read_map
from prism_plan.core.seeds import derive_seed
from prism_plan.core.tiles import WALL
from prism_plan.errors import UserError

#: Pairs per bucket (MovingAI's scenario files hold ten).
PER_BUCKET = 10
#: Width of a bucket in length units: bucket = floor(optimal / BUCKET_WIDTH).
BUCKET_WIDTH = 4
#: Starts drawn per map at most (each is one shortest-path search).
MAX_ROUNDS = 400
#: Rounds in a row that add no pair before the draw stops (the longest buckets are then out of reach).
IDLE_ROUNDS = 40
#: Stream tags of the draws.
PAIRS, HALVES = "drawn-pairs", "drawn-pairs-halves"


class DrawnPairsError(UserError):
    """A map (or folder of maps) of ``[world] map`` that cannot give drawn pairs."""


@dataclass(frozen=True)
class DrawnSource:
    """Maps without scenario files and the pairs drawn on them; the shape of a loaded scenario file."""

    map_path: Path
    maps: dict[str, np.ndarray]
    scenarios: tuple[Scenario, ...]
    levels: dict
    skipped: int = 0
    drawn: bool = True

    @property
    def tiles(self) -> np.ndarray:
        return next(iter(self.maps.values()))

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.tiles.shape[0]), int(self.tiles.shape[1]))

    def tiles_of(self, sc: Scenario) -> np.ndarray:
        return self.maps[sc.map]

    def hashes(self) -> dict[str, str]:
        """One SHA-256 over every map's name and bytes (a folder is one ``map`` role)."""
        files = map_files(self.map_path)
        digest = hashlib.sha256()
        for path in files:
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
        return {"map": digest.hexdigest()}


def map_files(path: Path) -> list[Path]:
    """The ``.map`` file, or a folder's ``*.map`` files in name order."""
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix == ".map" and p.is_file())
        if not files:
            raise DrawnPairsError(f"world.map: the folder {path} holds no .map files")
        return files
    if not path.is_file():
        raise DrawnPairsError(f"world.map: {path} does not exist (a .map file or a folder of them; a relative "
                              "path is read from the config file's folder)")
    return [path]


def move_graph(tiles: np.ndarray, connectivity: int) -> csr_matrix:
    """The map's moves as a sparse graph over flat cell indices (MovingAI lengths, no corner cutting)."""
    h, w = tiles.shape
    free = np.asarray(tiles) != WALL
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = free
    index = np.arange(h * w).reshape(h, w)
    rows, cols, weights = [], [], []
    for dr, dc in MOVES[connectivity]:
        ok = free & pad[1 + dr:h + 1 + dr, 1 + dc:w + 1 + dc]
        if dr and dc:  # both orthogonal neighbours passable
            ok &= pad[1 + dr:h + 1 + dr, 1:w + 1] & pad[1:h + 1, 1 + dc:w + 1 + dc]
        src = index[ok]
        rows.append(src)
        cols.append(src + dr * w + dc)
        weights.append(np.full(src.size, SQRT2 if dr and dc else 1.0))
    return csr_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w))


def start_half(tiles: np.ndarray, name: str, split: str) -> np.ndarray:
    """The free cells (flat indices) where ``split``'s pairs start: one half of a fixed permutation."""
    free = np.flatnonzero(np.asarray(tiles).ravel() != WALL)
    order = np.random.default_rng(derive_seed(0, HALVES, name)).permutation(free.size)
    half = free.size // 2
    return np.sort(free[order[:half]] if split == "test" else free[order[half:]])


def draw_pairs(tiles: np.ndarray, name: str, seed: int, split: str, connectivity: int) -> list[Scenario]:
    """The pairs of one map for (seed, split), in draw order (see the module doc)."""
    h, w = tiles.shape
    starts = start_half(tiles, name, split)
    if starts.size == 0:
        raise DrawnPairsError(f"world.map: {name} has too few free cells to draw start/goal pairs")
    graph = move_graph(tiles, connectivity)
    rng = np.random.default_rng(derive_seed(int(seed), PAIRS, split, name, int(connectivity)))
    counts: dict[int, int] = {}
    seen: set[tuple[int, int]] = set()
    out: list[Scenario] = []
    idle = 0
    for _ in range(MAX_ROUNDS):
        before = len(out)
        s = int(starts[rng.integers(starts.size)])
        dist = dijkstra(graph, indices=s)
        reach = np.flatnonzero(np.isfinite(dist))
        reach = reach[reach != s]
        if reach.size:
            buckets = np.floor(dist[reach] / BUCKET_WIDTH + 1e-9).astype(np.int64)
            for b in np.unique(buckets).tolist():
                if counts.get(b, 0) >= PER_BUCKET:
                    continue
                cands = reach[buckets == b]
                g = int(cands[rng.integers(cands.size)])
                if (s, g) in seen:
                    continue
                seen.add((s, g))
                counts[b] = counts.get(b, 0) + 1
                out.append(Scenario(int(b), name, w, h, divmod(s, w), divmod(g, w), float(dist[g])))
        idle = 0 if len(out) > before else idle + 1
        if (counts and all(n >= PER_BUCKET for n in counts.values())) or idle >= IDLE_ROUNDS:
            break
    if not out:
        raise DrawnPairsError(f"world.map: {name} has no two joined free cells to draw start/goal pairs from")
    return out


def load_drawn(map_path: str, seed: int, split: str, connectivity: int) -> tuple[Path, dict[str, np.ndarray],
                                                                                  tuple[Scenario, ...]]:
    """Every map of ``map_path`` (read-only tiles, by file name) and their interleaved pairs."""
    path = Path(map_path)
    maps: dict[str, np.ndarray] = {}
    for file in map_files(path):
        tiles = read_map(file)
        tiles.flags.writeable = False
        first = next(iter(maps.items()), None)
        if first is not None and first[1].shape != tiles.shape:
            raise DrawnPairsError(f"world.map: the maps of {path} must share one shape; {first[0]} is "
                                  f"{first[1].shape[1]}x{first[1].shape[0]}, {file.name} is "
                                  f"{tiles.shape[1]}x{tiles.shape[0]} (width x height)")
        maps[file.name] = tiles
    per_map = [draw_pairs(tiles, name, seed, split, connectivity) for name, tiles in maps.items()]
    longest = max(len(p) for p in per_map)
    pairs = tuple(p[k] for k in range(longest) for p in per_map if k < len(p))
    return path, maps, pairs
