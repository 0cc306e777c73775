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

    Everything is computed from RUN_DIR's results database (plus worldmodel-eval.json
    and checkpoint sidecars when present); the page opens from disk in any browser.
    """
    from prism_plan.reporting import write_report

    path = write_report(run_dir, compress_log=gzip_log)
    click.echo(str(path))
