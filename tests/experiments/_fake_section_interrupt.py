"""A stand-in system report module interrupted by Ctrl-C while it runs."""

from __future__ import annotations

from pathlib import Path

from dressbot.experiments.report_types import ReportSection


def build_section(profile: str, out_dir: Path, progress: bool) -> ReportSection:
    raise KeyboardInterrupt
