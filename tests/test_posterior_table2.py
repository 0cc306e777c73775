"""``python -m worldmodels.posterior.table2`` runs (it failed with an ImportError) and reports the
ESS over distinct particles beside Kish's."""

from __future__ import annotations

import json

from worldmodels.posterior.config import PosteriorConfig
from worldmodels.posterior.table2 import main, posterior_table2


def test_table2_reports_both_effective_sample_sizes():
    out = posterior_table2(worlds_per_level=1, levels=(0.0, 1.0), config=PosteriorConfig(walks=128, samples=0))
    assert out["snapshots"] == 8  # 2 levels x 1 world x 4 budgets
    assert 0 < out["ess_distinct_median"] <= out["ess_median"] <= 128
    assert 0.0 <= out["unknown_cell_accuracy"] <= 100.0
    assert set(out["by_budget"]) == {"0", "5", "10", "20"}


def test_the_module_entry_point_writes_its_file(tmp_path, capsys):
    path = tmp_path / "t2.json"
    main(["--worlds-per-level", "1", "--walks", "64", "--out", str(path)])
    printed = capsys.readouterr().out
    assert "ess_distinct_median" in printed and "ess_median" in printed
    assert json.loads(path.read_text())["snapshots"] == 20  # the paper's five levels
