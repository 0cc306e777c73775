"""Uncertainty with the world as the unit: cluster bootstrap, paired differences, Wilcoxon, Holm.

The protocol's case is a *world*: the (level, episode) pair, whose map, start
and goal are drawn from the protocol seed alone.  Every estimate of every
condition replays the same worlds, so the values of one world across estimates
are repeated measures of one case, not independent draws.  The variance that
decides whether a result generalises is the variance *between worlds*; the SD
across estimates (checkpoints or realisations) leaves it out, and an SE over all
episodes counts each world once per estimate.  Every function here therefore
takes a table with one row per world and one column per estimate (NaN where a
world has no value in that estimate, e.g. a failure for a successes-only
metric) and resamples *rows*.

The statistic is the protocol's own: the mean across estimates of each
estimate's mean over its worlds (:func:`protocol_mean`), so an interval belongs
to exactly the number the tables print.  Levels are fixed by the design (so many
episodes per level), so the overall bootstrap resamples worlds within each level
(``strata``).  Resampling is seeded (:data:`SEED`): a report stays a pure
function of its run folder, and every condition of a run is resampled with the
same world draws (common random numbers), which keeps intervals comparable.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: Fixed seed of every bootstrap of a run's summary and report (a function of the folder).
SEED = 20_211
#: Bootstrap replicates: the percentile limits of a 95 % interval move by about 1 % of its width.
N_BOOT = 2000
#: Two-sided level of every interval.
LEVEL = 0.95
#: Family-wise error rate the report's marks control (Holm).
ALPHA = 0.05


@dataclass(frozen=True)
class Interval:
    """A mean with its world-clustered bootstrap interval.

    ``se`` is the bootstrap standard error (SD of the replicates); ``worlds`` the
    number of worlds (clusters) the mean rests on.
    """

    mean: float | None
    low: float | None
    high: float | None
    se: float | None
    worlds: int

    def excludes(self, value: float = 0.0) -> bool:
        """Whether the interval lies wholly on one side of ``value`` (False without an interval)."""
        if self.low is None or self.high is None:
            return False
        return self.low > value or self.high < value

    def as_dict(self) -> dict[str, object]:
        ci = None if self.low is None or self.high is None else [self.low, self.high]
        return {"ci95": ci, "se_worlds": self.se, "worlds": self.worlds}


def protocol_mean(table: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray | float:
    """Mean across columns (estimates) of each column's weighted mean over rows (worlds), NaN-aware.

    ``weights`` is (worlds,) or (replicates, worlds): how often each world is drawn.
    Columns without a value of positive weight are left out of the mean across
    estimates, as :func:`prism_plan.metrics.summary.mean_sd` leaves out an estimate without
    successes.  Returns a float for 1-D weights (or None), an array per replicate otherwise.
    """
    table = np.asarray(table, dtype=float)
    present = ~np.isnan(table)
    values = np.where(present, table, 0.0)
    w = np.ones(table.shape[0]) if weights is None else np.asarray(weights, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        per_column = (w @ values) / (w @ present)  # (replicates, estimates) or (estimates,)
        finite = np.isfinite(per_column)
        count = finite.sum(axis=-1)
        out = np.where(finite, per_column, 0.0).sum(axis=-1) / count
    if np.ndim(out) == 0:
        return float(out) if count else float("nan")
    return np.where(count > 0, out, np.nan)


@lru_cache(maxsize=64)
def _counts(strata: tuple[int, ...], n_boot: int, seed: int) -> np.ndarray:
    """(n_boot, worlds) draw counts: each stratum's worlds resampled with replacement, its size kept."""
    rng = np.random.default_rng(seed)
    labels = np.asarray(strata)
    counts = np.zeros((n_boot, labels.size), dtype=np.int64)
    for label in dict.fromkeys(strata):
        idx = np.flatnonzero(labels == label)
        draws = rng.integers(0, idx.size, size=(n_boot, idx.size))
        # One bincount for all replicates: replicate b's draws are offset into its own block.
        flat = (draws + idx.size * np.arange(n_boot)[:, None]).ravel()
        counts[:, idx] = np.bincount(flat, minlength=n_boot * idx.size).reshape(n_boot, idx.size)
    counts.setflags(write=False)
    return counts


def cluster_bootstrap(table: np.ndarray, strata: Sequence[int] | np.ndarray | None = None, *,
                      n_boot: int = N_BOOT, seed: int = SEED, level: float = LEVEL) -> Interval:
    """The protocol mean of ``table`` (worlds × estimates) with a percentile interval over worlds.

    Whole rows (worlds) are resampled, within each stratum when ``strata`` (one label
    per row, e.g. the level) is given, so the repeated estimates of a world move
    together.  An all-missing table gives no mean; a single world gives no interval.
    """
    table = np.asarray(table, dtype=float)
    if table.ndim != 2:
        raise ValueError(f"table must be 2-D (worlds x estimates), got shape {table.shape}")
    rows = ~np.all(np.isnan(table), axis=1)
    labels = np.zeros(table.shape[0], dtype=np.int64) if strata is None else np.asarray(strata)
    if labels.shape != (table.shape[0],):
        raise ValueError(f"strata must give one label per world ({table.shape[0]}), got {labels.shape}")
    table, labels = table[rows], labels[rows]
    worlds = int(table.shape[0])
    if worlds == 0:
        return Interval(None, None, None, None, 0)
    mean = protocol_mean(table)
    if worlds < 2:
        return Interval(mean, None, None, None, worlds)
    codes = tuple(int(c) for c in np.unique(labels, return_inverse=True)[1])
    reps = protocol_mean(table, _counts(codes, n_boot, seed))
    reps = reps[np.isfinite(reps)]
    tail = 100 * (1 - level) / 2
    low, high = np.percentile(reps, [tail, 100 - tail])
    return Interval(mean, float(low), float(high), float(np.std(reps, ddof=1)), worlds)


def identical_across_estimates(table: np.ndarray) -> bool:
    """Whether every world has one value in all its estimates (a deterministic condition).

    Such a condition's SD across estimates is zero by construction: the estimates
    replay the same worlds with nothing random in between.
    """
    table = np.asarray(table, dtype=float)
    if table.size == 0 or table.shape[1] < 2:
        return False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows
        spread = np.nanmax(table, axis=1) - np.nanmin(table, axis=1)
    return bool(np.all(np.nan_to_num(spread) == 0.0))


def world_means(table: np.ndarray) -> np.ndarray:
    """Each world's mean over its estimates (NaN-aware): the one value per case a rank test uses."""
    table = np.asarray(table, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        means = np.nanmean(table, axis=1)
    return means[np.isfinite(means)]


def wilcoxon_p(differences: np.ndarray) -> float | None:
    """Two-sided Wilcoxon signed-rank p-value of per-world differences (scipy.stats.wilcoxon).

    Zero differences (worlds where the two conditions agree) are dropped first, as
    Wilcoxon's original procedure, so scipy uses its exact distribution on the
    non-zero ones where they are few; when every difference is zero there is no
    evidence of a difference and the p-value is 1.  None for an empty input.
    """
    from scipy.stats import wilcoxon

    d = np.asarray(differences, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return None
    d = d[d != 0]
    if d.size == 0:
        return 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ties: scipy notes it falls back to the normal approximation
        return float(wilcoxon(d, alternative="two-sided").pvalue)


def holm(pvalues: Sequence[float | None]) -> list[float | None]:
    """Holm's step-down adjusted p-values for one family of comparisons (None stays None).

    Sorted ascending, the k-th smallest of m is multiplied by (m − k + 1); the
    running maximum keeps the order; capped at 1.  Rejecting where the adjusted
    value is below α controls the family-wise error rate at α.
    """
    present = [(p, i) for i, p in enumerate(pvalues) if p is not None and not math.isnan(p)]
    out: list[float | None] = [None] * len(pvalues)
    running = 0.0
    m = len(present)
    for k, (p, i) in enumerate(sorted(present)):
        running = max(running, min(1.0, (m - k) * p))
        out[i] = running
    return out


@dataclass(frozen=True)
class PairedComparison:
    """Condition minus baseline on the same worlds: the mean difference, its interval, Wilcoxon p."""

    interval: Interval
    p_value: float | None
    identical: bool  # every world's difference is zero

    def as_dict(self) -> dict[str, object]:
        return {"mean": self.interval.mean, **self.interval.as_dict(), "wilcoxon_p": self.p_value,
                "identical": self.identical}


def paired_comparison(condition: np.ndarray, baseline: np.ndarray,
                      strata: Sequence[int] | np.ndarray | None = None, *,
                      n_boot: int = N_BOOT, seed: int = SEED) -> PairedComparison:
    """Differences per world and estimate (condition − baseline, both worlds × estimates, aligned).

    The interval resamples worlds (as :func:`cluster_bootstrap`); the rank test uses
    one value per world, its mean difference over estimates, so a world counts once.
    """
    diff = np.asarray(condition, dtype=float) - np.asarray(baseline, dtype=float)
    per_world = world_means(diff)
    return PairedComparison(cluster_bootstrap(diff, strata, n_boot=n_boot, seed=seed),
                            wilcoxon_p(per_world), bool(per_world.size and not np.any(per_world != 0)))


def intervals_note() -> dict[str, object]:
    """summary.json's description of its intervals and tests (so the file explains itself)."""
    return {"unit": "the world: the case (randomness level, episode); its estimates are repeated measures",
            "ci95": f"percentile cluster bootstrap over worlds ({N_BOOT} replicates, seed {SEED}); overall: "
                    "worlds resampled within each level, as the design fixes episodes per level",
            "se_worlds": "the bootstrap's standard error (SD of the replicates)",
            "sd": "sample SD across estimates: variability across checkpoints or realisations, not a CI",
            "wilcoxon_p": "two-sided Wilcoxon signed-rank p of the per-world mean differences (zeros dropped)",
            "holm_p": "Holm-adjusted across the paired matrix (every condition, overall and each level), per metric",
            "distinguishable": f"holm_p < {ALPHA} and ci95 excludes zero"}
