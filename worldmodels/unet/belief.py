"""From the U-Net's logits to a belief: log-probabilities, the training loss, and class probabilities.

The network factorises a map as the goal's cell, then every other unknown
cell's class given that it is not the goal:

    p(map) = p(goal = g) * prod over unknown c != g of p(class_c | not goal)

``p(goal = g)`` is a softmax of the goal logit over the unknown cells (known
cells are evidence: none of them is an unseen goal); once the goal is in
memory it is that cell.  A cell's five-class probability is then
``(1 - p_goal) * p(class | not goal)`` for empty, wall and slippery,
``p_goal`` for the goal, and 0 for the fifth channel, so each cell sums to 1
and the goal channel sums to 1 over the grid.  The training loss is the
negative log-likelihood of the true map under this factorisation, per unknown
cell: cross-entropy against the truth, so the optimum is the generator's
posterior.
"""

from __future__ import annotations

import torch
from torch.nn import functional as F

from prism_plan.core.tiles import GOAL, NUM_CHANNELS, UNKNOWN

#: Tile codes 0..2 (empty, wall, slippery) are the tile head's classes, in channel order.
TILE_CLASSES = 3


def goal_log_posterior(goal_logit: torch.Tensor, memory: torch.Tensor) -> torch.Tensor:
    """(N, H, W) log p(goal = cell); -inf off the candidates; rows with the goal unseen only are meaningful."""
    candidate = memory == UNKNOWN
    masked = goal_logit.masked_fill(~candidate, float("-inf")).flatten(1)
    return torch.log_softmax(masked, dim=1).view_as(goal_logit)


def loss_terms(logits: torch.Tensor, memory: torch.Tensor, truth: torch.Tensor) -> dict[str, torch.Tensor]:
    """Summed tile and goal cross-entropies and the unknown-cell count of one batch (tensors)."""
    unknown = memory == UNKNOWN
    goal_unseen = ~(memory == GOAL).flatten(1).any(1)
    tile_cells = unknown & (truth != GOAL)
    tile_ce = F.cross_entropy(logits[:, :TILE_CLASSES].permute(0, 2, 3, 1)[tile_cells],
                              truth[tile_cells], reduction="sum")
    logpost = goal_log_posterior(logits[:, TILE_CLASSES], memory).flatten(1)
    target = (truth == GOAL).flatten(1).float().argmax(1)
    goal_ce = -logpost[goal_unseen, target[goal_unseen]].sum()
    return {"tile_ce": tile_ce, "goal_ce": goal_ce, "cells": unknown.sum(),
            "goal_worlds": goal_unseen.sum()}


def loss(logits: torch.Tensor, memory: torch.Tensor, truth: torch.Tensor,
         goal_weight: float = 1.0) -> tuple[torch.Tensor, dict[str, float]]:
    """The negative log-likelihood per unknown cell (goal term times ``goal_weight``), and its parts.

    ``goal_weight = 1`` is the joint likelihood; any positive weight keeps both heads' optima
    at the posterior (each is a proper scoring rule) and only shifts how fast each learns.
    """
    t = loss_terms(logits, memory, truth)
    cells = t["cells"].clamp(min=1)
    total = (t["tile_ce"] + goal_weight * t["goal_ce"]) / cells
    with torch.no_grad():
        parts = {"loss": float((t["tile_ce"] + t["goal_ce"]) / cells), "tile_ce": float(t["tile_ce"] / cells),
                 "goal_ce": float(t["goal_ce"] / t["goal_worlds"].clamp(min=1))}
    return total, parts


def class_probs(logits: torch.Tensor, memory: torch.Tensor) -> torch.Tensor:
    """(N, 5, H, W) per-cell probabilities (known cells one-hot; goal channel = goal posterior)."""
    n, _, h, w = logits.shape
    unknown = memory == UNKNOWN
    known_goal = memory == GOAL
    goal_seen = known_goal.flatten(1).any(1)
    has_candidates = unknown.flatten(1).any(1)
    post = torch.exp(goal_log_posterior(logits[:, TILE_CLASSES], memory))
    post = torch.where((has_candidates & ~goal_seen)[:, None, None], post, torch.zeros_like(post))
    seen_goal = known_goal.float() / known_goal.flatten(1).sum(1).clamp(min=1)[:, None, None]
    goal = torch.where(goal_seen[:, None, None], seen_goal, post)
    tile = torch.softmax(logits[:, :TILE_CLASSES], dim=1) * (1.0 - goal)[:, None]
    probs = torch.cat([tile, goal[:, None], logits.new_zeros(n, NUM_CHANNELS - TILE_CLASSES - 1, h, w)], 1)
    known = F.one_hot(memory.clamp(min=0), NUM_CHANNELS).permute(0, 3, 1, 2).to(probs.dtype)
    return torch.where(unknown[:, None], probs, known)
