"""Table 2 for any world model: the generic path agrees with direct computations, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from prism_plan.cli import main
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.core.tiles import GOAL, UNKNOWN, WALL
from prism_plan.metrics.wm_eval import evaluate
from prism_plan.metrics.worldmodel import baselines, make_snapshots, one_hot5, pool_reliability
from worldmodels.centre_prior import CentrePriorWorldModel

LEVELS = (0.0, 0.5, 1.0)


@pytest.fixture(scope="module")
def snaps():
    return make_snapshots(4, LEVELS)


class _Truth:
    """Knows every world: returns the true map (its tiles and a one-hot belief)."""

    def __init__(self, snaps, hedge: float = 0.0):
        self.snaps, self.hedge, self.seen = snaps, hedge, 0

    def predict_batch(self, views, rngs):
        out = []
        for v in views:  # snapshots arrive in order
            i, self.seen = self.seen, self.seen + 1
            assert np.array_equal(self.snaps.memory[i], v.memory)
            p = one_hot5(self.snaps.truth[i][None])[0] * (1 - self.hedge) + self.hedge / 5
            out.append(MapHypothesis(tiles=self.snaps.truth[i].copy(), probs=p))
        return out


def test_the_centre_prior_through_the_plugin_path_is_the_centre_goal_row(snaps):
    got, _ = evaluate(CentrePriorWorldModel(), snaps, "centre-prior")
    want = baselines(snaps)["centre-goal"]
    for key, value in want.items():
        assert got[key] == pytest.approx(value), key
    assert got["has_probs"] is False


@pytest.mark.parametrize("hedge", [0.0, 0.3], ids=["certain", "hedged"])
def test_a_model_that_knows_the_truth_scores_perfectly(snaps, hedge):
    m, rel = evaluate(_Truth(snaps, hedge), snaps, "truth")
    assert m["unknown_cell_accuracy"] == 100.0 and m["goal_top1"] == 100.0 and m["goal_error"] == 0.0
    p_true = 1 - hedge + hedge / 5
    assert m["cross_entropy"] == pytest.approx(-np.log(p_true), rel=1e-5)
    assert m["brier"] == pytest.approx((1 - p_true) ** 2 + 4 * (hedge / 5) ** 2, rel=1e-5)
    unknown = snaps.memory == UNKNOWN
    assert sum(rel["count"]) == unknown.sum()
    pooled = pool_reliability([rel, rel])
    walls = (snaps.truth[unknown] == WALL).mean()
    # Walls are all predicted at P(wall) = p_true and come true always; the rest at hedge / 5, never.
    edges = np.array(pooled["edges"])
    hi, lo = (int(np.clip(np.digitize(v, edges[1:-1], right=True), 0, len(edges) - 2))
              for v in (p_true, hedge / 5))
    assert pooled["observed"][hi] == 1.0 and pooled["observed"][lo] == 0.0
    assert pooled["count"][hi] == 2 * round(walls * unknown.sum())
    assert pooled["predicted"][hi] == pytest.approx(p_true, rel=1e-5)
    for key in ("0", "5", "10", "20"):
        assert m["by_budget"][key]["unknown_cell_accuracy"] == 100.0


def test_eval_worldmodel_cli_scores_several_models_and_the_gap_to_the_oracle(tmp_path):
    out = tmp_path / "eval"
    r = CliRunner().invoke(main, ["eval-worldmodel", "--world-models", "centre-prior,memory", "--worlds", "10",
                                  "--seeds", "1-2", "--out", str(out), "--profile", "smoke"])
    assert r.exit_code == 0, r.output
    data = json.loads((out / "worldmodel-eval.json").read_text())
    assert set(data["models"]) == {"centre-prior", "memory"} and "checkpoints" not in data
    assert list(data["models"]["centre-prior"]["estimates"]) == ["centre-prior"]    # deterministic: once
    assert data["models"]["centre-prior"]["mean"]["goal_top1"] == data["baselines"]["centre-goal"]["goal_top1"]
    assert data["reliability"] == {} and data["gaps"] == {}


@pytest.mark.parametrize("args, words", [
    (["--world-models", "gan,nonesuch"], "unknown worldmodel 'nonesuch'"),
    (["--world-models", "gan,gan"], "list each registered world model once"),
    (["--world-models", "gan,centre-prior", "--checkpoints", "somewhere"], "NAME=DIR"),
    (["--world-models", "centre-prior", "--checkpoints", "somewhere"], "no [centre-prior] checkpoint_dir"),
], ids=["unknown-model", "listed-twice", "ambiguous-checkpoints", "model-without-checkpoints"])
def test_eval_worldmodel_bad_input_is_one_line(tmp_path, args, words):
    r = CliRunner().invoke(main, ["eval-worldmodel", "--worlds", "5", "--out", str(tmp_path), *args])
    assert r.exit_code == 2 and words in r.output and "Traceback" not in r.output


def test_the_goal_score_comes_from_the_goal_channel(snaps):
    """A model whose goal channel points elsewhere than its tiles is scored on the channel."""

    class Split(_Truth):
        def predict_batch(self, views, rngs):
            hyps = super().predict_batch(views, rngs)
            out = []
            for v, h in zip(views, hyps):
                p = h.probs.copy()
                p[GOAL] = np.where(v.memory == UNKNOWN, 1.0, 0.0) / max((v.memory == UNKNOWN).sum(), 1)
                p[GOAL][0, 0] += 1.0 if v.memory[0, 0] == UNKNOWN else 0.0
                out.append(MapHypothesis(tiles=h.tiles, probs=p))
            return out
    m, _ = evaluate(Split(snaps), snaps, "split")
    assert m["unknown_cell_accuracy"] == 100.0 and m["goal_top1"] < 100.0
