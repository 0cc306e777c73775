"""The rules of the plug-in contracts and the error a broken one raises (:mod:`prism_plan.testing`).

:class:`ContractError` is an :class:`AssertionError`: a broken contract is a failed
test of the plug-in, not a user's bad input (a :class:`~prism_plan.errors.UserError`
would be reported as one line and exit 2), and pytest shows it with its message.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from prism_plan.runs.config import Config, apply_overrides, load_config
from prism_plan.testing.cases import render
from prism_plan.contracts.interfaces import PluginContext, build_plugin, hook
from prism_plan.contracts.sealing import seal

RULES: dict[str, str] = {
    "builds": "it is built from a PluginContext (from_context) or with no arguments",
    "valid-path": "on a known map it returns a valid path from start to goal where one exists",
    "no-path": "it returns None where no path exists",
    "inputs-unmodified": "it accepts read-only inputs and leaves every input unmodified",
    "same-seed": "the same seed gives the same output",
    "pickles": "it pickles (for worker processes) and the copy gives the same output",
    "accepts-changes": "with accepts_changes = True, answers given change hints equal answers without them",
    "batch": "predict_batch / act_batch entry i equals the one-by-one call and draws from generator i as it would",
    "draws-in-order": "with draws_in_order = True, a generator given k times in one batch ends as after k calls",
    "hypothesis": "predict returns a MapHypothesis of the view's shape: tile codes -1..3, probs 5xHxW in [0, 1], "
                  "samples KxHxW of known tiles with one goal each",
    "follows-evidence": "with hypothesis_follows_evidence = True, its tiles change between steps only where the "
                        "evidence changed",
    "supports-size": "supports_size answers a bool, and the plug-in runs on every size it accepts",
    "action": "act returns an index of one of the grid's moves (0-3, or 0-7 when 8-connected)",
    "world-model": "the world model a policy names is a registered world model",
    "no-peeking": "trajectories are identical when everything the agent never saw is changed",
}

#: Planners may take long on their first call (numba compiles); the check lifts the episode budget.
CHECK_OVERRIDES = {"navigation": {"planner_time_limit_s": 600.0}}
SEED = 7


class ContractError(AssertionError):
    """A plug-in broke a rule of its contract: ``rule`` is a key of :data:`RULES`, ``example`` the case."""

    def __init__(self, plugin: str, rule: str, detail: str, example: str = "") -> None:
        self.plugin, self.rule, self.detail, self.example = plugin, rule, detail, example
        text = f"{plugin} breaks rule {rule!r} ({RULES[rule]}): {detail}"
        super().__init__(text + (f"\nexample:\n{example}" if example else ""))


def plugin_name(obj: Any) -> str:
    return str(getattr(obj, "name", None) or getattr(obj, "__name__", None) or type(obj).__name__)


def check_config(config: Config | None = None) -> Config:
    """The configuration a check builds with: ``config`` (default ``smoke``), the planner budget lifted."""
    return apply_overrides(config or load_config("smoke"), CHECK_OVERRIDES, "check")


def with_world(config: Config, **world: Any) -> Config:
    return apply_overrides(config, {"world": world}, "check")


def build(cls: Any, config: Config, who: str, estimate: int = 0) -> Any:
    try:
        return build_plugin(cls, PluginContext(config, estimate))
    except Exception as exc:
        raise ContractError(who, "builds", f"building it raised {type(exc).__name__}: {exc}") from exc


def sizes(cls: Any, config: Config, who: str, extra: int = 7) -> list[int]:
    """The square sizes to check: the configured one and ``extra``, those supports_size accepts."""
    check = hook(cls, "supports_size")
    wanted = list(dict.fromkeys([config.world.size, extra]))
    if check is None:
        return wanted
    answers = {n: check(seal(with_world(config, size=n)), n, n) for n in wanted}
    bad = {n: a for n, a in answers.items() if not isinstance(a, (bool, np.bool_))}
    if bad:
        raise ContractError(who, "supports-size", f"supports_size answered {bad} (not bools)")
    accepted = [n for n, a in answers.items() if a]
    if not accepted:
        raise ContractError(who, "supports-size", f"it accepts none of the sizes {wanted} (give a config "
                                                  "whose world.size it supports)")
    return accepted


def check_pickle(who: str, entry: Any, obj: Any, output: Callable[[Any], Any], expected: Any) -> None:
    """The entry-point object pickles by reference, the built object round-trips and answers the same.

    Worker processes build plug-ins from their entry points; a built object that pickles can also be
    shipped (Ray actors, a user's own pool)."""
    try:
        if pickle.loads(pickle.dumps(entry)) is not entry:
            raise ContractError(who, "pickles", "its entry-point object does not pickle by reference")
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        raise ContractError(who, "pickles", f"pickling its entry-point object raised {exc}") from exc
    try:
        copy = pickle.loads(pickle.dumps(obj))
        again = pickle.loads(pickle.dumps(type(obj)))
    except Exception as exc:
        raise ContractError(who, "pickles", f"pickling raised {type(exc).__name__}: {exc}") from exc
    if again is not type(obj):
        raise ContractError(who, "pickles", "its class does not pickle by reference (define it at module level)")
    if expected is not None and not equal(output(copy), expected):  # None: not repeatable (deterministic = False)
        raise ContractError(who, "pickles", "the unpickled copy gives other output than the original")


def equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return a is not None and b is not None and np.shape(a) == np.shape(b) and np.allclose(a, b, atol=1e-5)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b))
    return a == b


def first_difference(cases: Sequence[Any], a: list, b: list) -> str:
    for case, x, y in zip(cases, a, b):
        if not equal(x, y):
            shown = render(case.tiles, case.start, case.goal) if hasattr(case, "tiles") else str(case)
            return f"{getattr(case, 'label', '')}\n{shown}\n  {x}\n  vs {y}"
    return ""
