"""Seed derivation: golden values (the shipped results rest on these streams) and its properties."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core import seeds
from prism_plan.core.seeds import agent_seed, derive_seed, rng, world_seed

# Recorded from the code that produced reports/paper (base seed 0).  A change
# here means every world and every agent decision of the shipped results moves.
GOLDEN = [
    pytest.param(lambda: derive_seed(0), 7896617691693857887, id="base-only"),
    pytest.param(lambda: derive_seed(0, "world"), 5401684223727969494, id="world-tag"),
    pytest.param(lambda: world_seed(0, 0.5, 3), 7130226447297196443, id="world-0.5-ep3"),
    pytest.param(lambda: world_seed(0, 0.0, 0), 8115735761244333711, id="world-0.0-ep0"),
    pytest.param(lambda: world_seed(7, 1.0, 99), 271877400919661581, id="world-base7"),
    pytest.param(lambda: agent_seed(0, "memory+astar", 0, 0.5, 3), 6818248572811436263, id="agent"),
    pytest.param(lambda: agent_seed(3, "gan+astar", 4, 0.25, 17), 563371909119469350, id="agent-base3"),
    pytest.param(lambda: derive_seed(0, seeds.GAN_TRAIN, 1), 4141494665041076181, id="gan-train"),
    pytest.param(lambda: derive_seed(0, seeds.DQN_TRAIN, "memory", 2), 4960090016943393804, id="dqn-train"),
    pytest.param(lambda: derive_seed(0, seeds.WORLDMODEL_EVAL, 0.75, 5), 3476661240376162016,
                 id="worldmodel-eval"),
]


@pytest.mark.parametrize(("make", "expected"), GOLDEN)
def test_golden_seeds(make, expected):
    assert make() == expected


def test_seeds_fit_in_63_bits_and_are_not_all_small():
    values = [world_seed(0, level, e) for level in (0.0, 0.25, 0.5, 0.75, 1.0) for e in range(200)]
    assert all(0 <= v < 2 ** 63 for v in values)
    assert max(values) >= 2 ** 62  # the top bit of the 63 is used
    assert len(set(values)) == len(values)


def test_every_key_part_matters():
    base = agent_seed(0, "memory+astar", 1, 0.5, 3)
    variants = [agent_seed(1, "memory+astar", 1, 0.5, 3), agent_seed(0, "memory+ompl-prm", 1, 0.5, 3),
                agent_seed(0, "memory+astar", 2, 0.5, 3), agent_seed(0, "memory+astar", 1, 0.75, 3),
                agent_seed(0, "memory+astar", 1, 0.5, 4)]
    assert base not in variants and len(set(variants)) == len(variants)
    # Worlds depend on (level, episode) only, and not on an agent stream.
    assert world_seed(0, 0.5, 3) != agent_seed(0, "memory+astar", 1, 0.5, 3)
    assert world_seed(0, 0.5, 3) != world_seed(0, 0.25, 3) != world_seed(0, 0.25, 4)


def test_part_order_matters_and_strings_differ_from_their_hash_free_numbers():
    assert derive_seed(0, "a", "b") != derive_seed(0, "b", "a")
    assert derive_seed(0, 1, 2) != derive_seed(0, 2, 1)
    assert derive_seed(0, "3") != derive_seed(0, 3)


@pytest.mark.parametrize(("a", "b"), [(0.5, 0.5000000001), (0.25, 0.2500004), (1, 1.0)],
                         ids=["float-noise", "below-a-millionth", "int-vs-float"])
def test_levels_are_keyed_to_a_millionth(a, b):
    assert world_seed(0, a, 0) == world_seed(0, b, 0)


def test_levels_a_millionth_apart_differ():
    assert world_seed(0, 0.25, 0) != world_seed(0, 0.250001, 0)
    assert derive_seed(0, 0.000001) != derive_seed(0, 0.0) == derive_seed(0, 0)


def test_rng_is_numpy_default_rng_of_the_seed():
    a, b = rng(12345), np.random.default_rng(12345)
    assert isinstance(a, np.random.Generator)
    assert np.array_equal(a.integers(0, 1 << 30, 8), b.integers(0, 1 << 30, 8))


@pytest.mark.parametrize("text, expected", [("1-5", [1, 2, 3, 4, 5]), ("1,3,5", [1, 3, 5]), ("2-3,7", [2, 3, 7]),
                                            (" 4 ", [4]), ("5-5", [5]), ("3,1", [3, 1])],
                         ids=["range", "list", "range-and-list", "spaces", "one-wide-range", "order-kept"])
def test_parse_seeds_lists_checkpoint_numbers_in_order(text, expected) -> None:
    from prism_plan.core.seeds import parse_seeds

    assert parse_seeds(text) == expected


@pytest.mark.parametrize("text, says", [("0", "positive"), ("", "positive"), ("3-1", "ranges"), ("a", "ranges"),
                                        ("1,1", "listed twice"), ("1-2,2", "listed twice"), ("-1", "ranges")],
                         ids=["zero", "empty", "backwards", "word", "twice", "overlap", "negative"])
def test_parse_seeds_refuses_with_the_option_named(text, says) -> None:
    from prism_plan.core.seeds import parse_seeds
    from prism_plan.errors import UserError

    with pytest.raises(UserError, match=says) as err:
        parse_seeds(text, "--checkpoints")
    assert str(err.value).startswith(f"--checkpoints {text!r}")


def test_every_stream_tag_is_distinct() -> None:
    """Each purpose (worlds, agents, evaluation, each trainer) draws from its own stream."""
    from prism_plan.core import seeds

    tags = [seeds.WORLD, seeds.AGENT, seeds.WORLDMODEL_EVAL, seeds.GAN_TRAIN, seeds.UNET_TRAIN, seeds.DQN_TRAIN]
    assert len(set(tags)) == len(tags)
