"""Every registered world model, planner and policy keeps its contract and does not peek (issues 20, 21).

One test per plug-in, by registry name: the contract check of its kind
(prism_plan.testing) and check_no_peeking.  Budgets are small so that the whole
file stays within seconds per plug-in: OMPL's optimizing rounds, the
posterior's particles and the step cap are cut (no rule depends on them).  A
plug-in added to the registry is checked without a change here.
"""

from __future__ import annotations

import pytest

from prism_plan.contracts import registry
from prism_plan.runs.config import load_config
from prism_plan.testing import check_no_peeking, check_planner, check_policy, check_world_model

CHECKS = {"worldmodel": check_world_model, "planner": check_planner, "policy": check_policy}
PLUGINS = [(kind, name) for kind in CHECKS for name in registry.names(kind)]

#: Small budgets, per section, applied where the section exists (a plug-in's package may be absent).
BUDGETS = {
    "navigation": {"max_steps": 30},
    "ompl": {"optimizing_time_s": 0.001},
    "posterior": {"walks": 256, "samples": 4},
}


def _config():
    config = load_config("smoke")
    return load_config("smoke", overrides={k: v for k, v in BUDGETS.items() if k in config.section_names()})


@pytest.mark.parametrize("kind, name", PLUGINS, ids=[f"{k}:{n}" for k, n in PLUGINS])
def test_registered_plugin_keeps_its_contract_and_does_not_peek(kind, name):
    failure = registry.load_failure(kind, name)
    if failure is not None:
        pytest.skip(f"{kind} {name!r} does not load here: {failure}")
    cls = registry.load(kind, name)
    config = _config()
    CHECKS[kind](cls, config=config, name=name)
    check_no_peeking(cls, kind=kind, config=config, name=name)


def test_every_kind_has_registered_plugins():
    assert {kind for kind, _ in PLUGINS} == set(CHECKS)
