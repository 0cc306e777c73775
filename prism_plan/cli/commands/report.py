"""``prism-plan report RUN_DIR``: the HTML report and OMPL benchmark log of a run folder."""

from __future__ import annotations

from pathlib import Path

import click

from prism_plan.errors import user_errors


@click.command("report")
@click.argument("run_dir", type=click.Path(path_type=Path))
@click.option("--gzip-log", is_flag=True,
              help="Write ompl-benchmark.log.gz instead of the plain log (a paper-size log is ~20 MB; gunzip "
                   "it for Planner Arena).")
@user_errors
def command(run_dir: Path, gzip_log: bool) -> None:
    """Write RUN_DIR/index.html (tables, figures, example episodes) and RUN_DIR/ompl-benchmark.log.

    A folder of run folders (``prism-plan scaling``'s study folder) gets the scaling
    page instead: RUN_DIR/index.html with every size's numbers side by side.

    Everything is computed from RUN_DIR's results database (plus worldmodel-eval.json
    and checkpoint sidecars when present); the page opens from disk in any browser.
    """
    from prism_plan.reporting import write_report
    from prism_plan.runs.store import DB_NAME

    if run_dir.is_dir() and not (run_dir / DB_NAME).is_file() and any(run_dir.glob(f"*/{DB_NAME}")):
        from prism_plan.reporting.scaling import (
            write_scaling_report,  # a study: one run folder per size
        )

        click.echo(str(write_scaling_report(run_dir)))
        return
    path = write_report(run_dir, compress_log=gzip_log)
    click.echo(str(path))
