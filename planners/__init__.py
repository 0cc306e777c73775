"""Decision modules shipped with prism-plan, each a plug-in registered like a third-party one.

- ``astar``: the reference A* (4- or 8-connected), ``dstar-lite``: incremental D* Lite;
- ``ompl-*``: OMPL's sampling-based planners on the grid (:mod:`planners.ompl`);
- ``astar-risk``, ``goal-commit``, ``hindsight``: decision rules that read the world
  model's probabilities and samples (:mod:`planners.belief`);
- ``dqn-*``: the paper's learned DQN policies (:mod:`planners.dqn`), with their own
  configuration section and ``prism-plan train dqn``.
"""

from prism_plan import caches as _caches

# numba's cache under the user cache directory, set before any kernel module imports numba
# (a read-only install caches too; see prism_plan.caches).
_caches.configure()
