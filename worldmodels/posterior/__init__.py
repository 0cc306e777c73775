"""The ``posterior`` world model: the exact Bayesian belief over the project's own generator.

An oracle and the ceiling of any world-model comparison: it knows the
generator (:func:`prism_plan.core.worlds.generate_world`) and integrates over the
randomness level, the goal and the carved walk by sequential Monte Carlo.

* :mod:`.walk` - the generator's prior: goal squares per level, the walk's step law;
* :mod:`.likelihood` - cell classes given the carved set, the memory's likelihood;
* :mod:`.smc` - vectorised sequential Monte Carlo over walks;
* :mod:`.exact` - brute-force enumeration for tiny grids (the test oracle);
* :mod:`.model` - the world-model plug-in.
"""

from __future__ import annotations

from worldmodels.posterior.config import PosteriorConfig
from worldmodels.posterior.model import PosteriorWorldModel

__all__ = ["PosteriorConfig", "PosteriorWorldModel"]
