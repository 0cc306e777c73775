"""The generator's four-term loss and the discriminator's loss (GAN Training).

L_G = 0.25 L_adv + 1.0 L_recon,unknown + 2.0 L_recon,known + 0.005 L_goal, with
L_goal = L_bce_goal + 0.5 L_entropy_goal + 0.5 L_sum_goal.

Every function takes tensors with a leading seed axis ``K`` (K = 1 for one
model) and returns per-seed values of shape (K,): the seeds of an ensemble never
mix.  Readings where the paper is silent:

* cross-entropies are per-cell means pooled over the batch (unknown cells and
  known cells separately; a batch without such cells contributes 0);
* L_bce_goal: BCE of the goal-channel probability against the true goal
  indicator over the known cells of samples whose goal is in memory;
* L_entropy_goal: entropy of the goal channel normalised to sum 1 over cells,
  mean over samples;  L_sum_goal = (sum_i p_goal,i - 1)^2, mean over samples;
* L_adv: BCE of D(softmax(logits)) against 1.0 (smoothing only in D's labels);
* D loss: mean of BCE(D(real), 0.95) and BCE(D(fake), 0.05).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

from prism_plan.core.tiles import GOAL
from worldmodels.gan.config import GANConfig

_EPS = 1e-8
TERMS = ("total", "adv", "recon_unknown", "recon_known", "goal", "goal_bce", "goal_entropy", "goal_sum")


def _masked_mean(values: Tensor, mask: Tensor) -> Tensor:
    """Mean of ``values`` over ``mask`` per seed: (K, B, N) -> (K,)."""
    # where, not multiply: a non-finite value outside the mask must not turn the mean into NaN.
    total = torch.where(mask, values, values.new_zeros(())).sum((1, 2))
    return total / mask.sum((1, 2)).clamp(min=1).to(values.dtype)


def goal_terms(probs_goal: Tensor, target_goal: Tensor, known: Tensor, goal_known: Tensor,
               log_p: Tensor | None = None, log_not_p: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor]:
    """(bce, entropy, sum) parts of the goal term, each (K,).

    probs_goal, target_goal, known: (K, B, H*W); goal_known: (K, B) bool.  ``log_p`` and
    ``log_not_p`` (log p_goal and log(1 - p_goal)) are taken from the log-softmax when
    given: a confident generator drives p_goal to exactly 0 or 1 in float32, where
    log(p) or log(1 - p) of the probability itself is infinite (and training turns NaN).
    """
    if log_p is None or log_not_p is None:
        p = probs_goal.clamp(_EPS, 1.0 - _EPS)
        log_p, log_not_p = torch.log(p), torch.log1p(-p)
    bce = -(target_goal * log_p + (1.0 - target_goal) * log_not_p)
    bce = _masked_mean(bce, known & goal_known.unsqueeze(-1))
    total = probs_goal.sum(-1)
    q = probs_goal / total.unsqueeze(-1).clamp(min=_EPS)
    entropy = -(q * torch.log(q.clamp(min=_EPS))).sum(-1).mean(-1)
    sum_term = ((total - 1.0) ** 2).mean(-1)
    return bce, entropy, sum_term


def generator_loss(cfg: GANConfig, logits: Tensor, target: Tensor, known: Tensor, goal_known: Tensor,
                   d_logit: Tensor) -> dict[str, Tensor]:
    """All terms, each (K,).

    logits: (K, B, 5, H*W); target: (K, B, H*W) class indices; known: (K, B, H*W)
    bool (cell known in memory); goal_known: (K, B) bool; d_logit: (K, B, 1),
    the discriminator's score of softmax(logits).
    """
    logp = torch.log_softmax(logits, dim=2)
    ce = -logp.gather(2, target.unsqueeze(2)).squeeze(2)
    unknown_ce = _masked_mean(ce, ~known)
    known_ce = _masked_mean(ce, known)
    probs_goal = logp[:, :, GOAL].exp()
    others = [c for c in range(logits.shape[2]) if c != GOAL]
    log_not_goal = torch.logsumexp(logp[:, :, others], dim=2)   # log(1 - p_goal), stable
    g_bce, g_ent, g_sum = goal_terms(probs_goal, (target == GOAL).to(logits.dtype), known, goal_known,
                                     logp[:, :, GOAL], log_not_goal)
    goal = g_bce + cfg.goal_entropy_weight * g_ent + cfg.goal_sum_weight * g_sum
    adv = F.binary_cross_entropy_with_logits(d_logit, torch.ones_like(d_logit), reduction="none").mean((1, 2))
    total = (cfg.weight_adv * adv + cfg.weight_unknown * unknown_ce + cfg.weight_known * known_ce
             + cfg.weight_goal * goal)
    return {"total": total, "adv": adv, "recon_unknown": unknown_ce, "recon_known": known_ce,
            "goal": goal, "goal_bce": g_bce, "goal_entropy": g_ent, "goal_sum": g_sum}


def discriminator_loss(cfg: GANConfig, real_logit: Tensor, fake_logit: Tensor) -> Tensor:
    """Per-seed (K,) smoothed-label BCE, mean of the real and the fake halves."""
    real = F.binary_cross_entropy_with_logits(real_logit, torch.full_like(real_logit, cfg.label_real),
                                              reduction="none").mean((1, 2))
    fake = F.binary_cross_entropy_with_logits(fake_logit, torch.full_like(fake_logit, cfg.label_fake),
                                              reduction="none").mean((1, 2))
    return 0.5 * (real + fake)
