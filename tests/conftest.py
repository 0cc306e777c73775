from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core.worlds import generate_world


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread():
    """One torch thread for the whole suite: on two shared cores more threads
    oversubscribe them (measured about 10x slower here), as in the harness's workers."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(autouse=True)
def _work_in_tmp_path(tmp_path, monkeypatch):
    """Every test runs in its own temporary folder, so commands that default to ``runs/...``
    (and the subprocesses tests start) never write into the checkout."""
    monkeypatch.chdir(tmp_path)


@pytest.fixture(scope="session")
def worlds() -> list:
    """A fixed sample of generated 10x10 worlds across the five paper levels."""
    rng = np.random.default_rng(12345)
    return [generate_world(10, level, rng) for level in (0.0, 0.25, 0.5, 0.75, 1.0) for _ in range(60)]


@pytest.fixture(scope="session")
def small_report_run(tmp_path_factory):
    """A smoke compare of memory and centre-prior with A* (one paper condition, one other), with its report."""
    from click.testing import CliRunner

    from prism_plan.cli import main
    from prism_plan.reporting import write_report

    out = tmp_path_factory.mktemp("small-report") / "smoke"
    result = CliRunner().invoke(main, ["compare", "--profile", "smoke", "--no-dqn", "--no-report",
                                       "--world-models", "memory,centre-prior", "--planners", "astar",
                                       "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    write_report(out)
    return out
