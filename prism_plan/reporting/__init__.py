"""Comparison reports: the paper's tables and figures for a run folder, plus an OMPL benchmark log."""

from __future__ import annotations

from prism_plan.reporting.benchmark_log import LOG_NAME, write_benchmark_log
from prism_plan.reporting.report import REPORT_NAME, write_report

__all__ = ["LOG_NAME", "REPORT_NAME", "write_benchmark_log", "write_report"]
