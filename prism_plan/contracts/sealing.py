"""The configuration a plug-in sees: the run's, with the protocol's base seed hidden.

Every true world of a generated run is ``protocol_world(level, episode,
protocol.seed, world)``: a plug-in holding the base seed could regenerate the
world it plays and every other evaluation world (issue 21).  So the config in a
:class:`~prism_plan.contracts.interfaces.PluginContext`, and the one a ``supports_size``
hook reads, carries a :class:`SealedProtocol`: the protocol's levels, episode
counts and estimates (the posterior's prior needs the levels), without ``seed``.
Reading ``protocol.seed`` there raises an ``AttributeError`` that says why.

Only what plug-ins see changes: the harness keeps the full configuration, so
seeds, rows and run folders are as before.  ``prepare`` (training before a run,
e.g. DQN checkpoints) still receives the full configuration: training seeds are
derived from the base seed under their own labels.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass, replace
from typing import Any

from prism_plan.core.settings import ProtocolConfig

__all__ = ["SealedProtocol", "seal"]


@dataclass(frozen=True)
class SealedProtocol:
    """:class:`~prism_plan.core.settings.ProtocolConfig` without ``seed``."""

    randomness_levels: tuple[float, ...]
    episodes_per_level: int
    estimates: int
    chunk_size: int

    @classmethod
    def of(cls, protocol: ProtocolConfig) -> SealedProtocol:
        return cls(**{f.name: getattr(protocol, f.name) for f in fields(cls)})

    def __getattr__(self, name: str) -> Any:
        if name == "seed":
            raise AttributeError("protocol.seed is hidden from plug-ins: with it every evaluation world "
                                 "could be regenerated (derive randomness from the generator you are given)")
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")


def seal(config: Any) -> Any:
    """``config`` with its protocol sealed; anything without a :class:`ProtocolConfig` is returned as is."""
    protocol = getattr(config, "protocol", None)
    if not isinstance(protocol, ProtocolConfig) or not is_dataclass(config):
        return config
    return replace(config, protocol=SealedProtocol.of(protocol))
