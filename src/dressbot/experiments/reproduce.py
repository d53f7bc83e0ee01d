"""``dressbot reproduce``: run every system's experiments and write one report.

Each system ``key`` provides ``dressbot.tasks.<key>.report.build_section(profile, out_dir, progress)``.
They are imported lazily, one at a time: a system whose report module is not in this build is shown as
"not available" (and does not fail the run); a present one that raises is shown as failed with its
error, its traceback is kept in ``<out>/<key>/error.txt``, and the run's exit status is non-zero.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import subprocess
import time
import traceback
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from tqdm import tqdm

from dressbot import __version__
from dressbot.core.checks import check_choice
from dressbot.core.errors import InputError
from dressbot.experiments import runner
from dressbot.experiments.report import SYSTEM_TITLES, ReportMeta, SectionOutcome, write_report
from dressbot.experiments.report_types import Profile, ReportSection

log = logging.getLogger(__name__)

SYSTEMS: tuple[str, ...] = tuple(SYSTEM_TITLES)
PROFILES: tuple[str, ...] = ("tiny", "quick", "full")

#: system key -> module providing ``build_section`` (tests point these at stand-ins)
SECTION_MODULES: dict[str, str] = {key: f"dressbot.tasks.{key}.report" for key in SYSTEMS}


def _module_present(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:  # a parent package is missing
        return False


def run_section(key: str, module_name: str, profile: Profile, out_dir: Path, progress: bool) -> SectionOutcome:
    """Import ``module_name`` and run its ``build_section``; never raises for the section's own errors."""
    if not _module_present(module_name):
        return SectionOutcome(key, "missing", reason=f"no module {module_name} in this build yet")
    section_dir = out_dir / key
    section_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        module = importlib.import_module(module_name)
        build = getattr(module, "build_section", None)
        if build is None:
            raise InputError(f"{module_name} defines no build_section(profile, out_dir, progress)")
        section = build(profile, section_dir, progress)
        if not isinstance(section, ReportSection):
            raise InputError(f"{module_name}.build_section returned {type(section).__name__}, not ReportSection")
    except Exception as exc:  # a failing section must not take the others down
        elapsed = time.perf_counter() - t0
        (section_dir / "error.txt").write_text(traceback.format_exc(), encoding="utf-8")
        log.error("%s: build_section failed after %.1f s: %s", key, elapsed, exc)
        return SectionOutcome(key, "failed", reason=f"{type(exc).__name__}: {exc}", elapsed_s=elapsed)
    elapsed = time.perf_counter() - t0
    # figure paths relative to the section directory become relative to the report directory
    section.figures = [
        (p if Path(p).is_absolute() or (out_dir / p).exists() else Path(key) / p, cap) for p, cap in section.figures
    ]
    return SectionOutcome(key, "ok", section=section, elapsed_s=elapsed)


def _git_commit() -> str:
    try:
        res = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            cwd=Path(__file__).resolve().parent,
        )
    except (OSError, subprocess.SubprocessError):
        return ""
    return res.stdout.strip() if res.returncode == 0 else ""


def reproduce(
    profile: Profile = "quick",
    out_dir: str | Path = "out/report",
    only: Sequence[str] | None = None,
    progress: bool = True,
    backend: runner.Backend = "local",
    address: str | None = None,
    modules: Mapping[str, str] | None = None,
) -> tuple[list[SectionOutcome], dict[str, Path]]:
    """Run the systems' report sections and write ``index.html`` + ``summary.json`` in ``out_dir``.

    Args:
        profile: ``"tiny"`` (tests), ``"quick"`` (default, minutes) or ``"full"`` (the papers' counts).
        out_dir: report directory; each system writes its files in ``<out_dir>/<key>/``.
        only: subset of :data:`SYSTEMS` to run (default: all).
        progress: show progress bars (stderr).
        backend: trial backend every system's ``run_trials`` uses by default.
        address: Ray cluster address for ``backend="ray"`` (default: a local Ray runtime).
        modules: override of :data:`SECTION_MODULES` (key -> module name).

    Returns:
        outcomes: one per system run, in report order.
        paths: ``{"html": ..., "json": ...}``.
    """
    check_choice(profile, "profile", PROFILES)
    runner.check_choice_backend(backend)
    keys = list(SYSTEMS) if not only else list(dict.fromkeys(only))
    for k in keys:
        check_choice(k, "only", SYSTEMS)
    mods = {**SECTION_MODULES, **(modules or {})}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    outcomes: list[SectionOutcome] = []
    ray_started = _start_ray(address) if backend == "ray" else False
    interrupted = False
    try:
        with runner.use_backend(backend, address):
            bar = tqdm(keys, desc="reproduce", unit="paper", disable=not progress)
            for key in bar:
                bar.set_postfix_str(key)
                outcomes.append(run_section(key, mods[key], profile, out, progress))
            bar.close()
    except KeyboardInterrupt:
        # write what finished; the interrupted system resumes from its trial streams on the next run
        interrupted = True
        done = {o.key for o in outcomes}
        outcomes += [
            SectionOutcome(k, "failed", reason="interrupted (Ctrl-C); run again to resume")
            for k in keys
            if k not in done
        ]
    finally:
        if ray_started:
            import ray

            ray.shutdown()
    meta = ReportMeta(
        profile=profile,
        created_utc=datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        dressbot_version=__version__,
        git_commit=_git_commit(),
        backend=backend if backend == "local" or not address else f"ray@{address}",
    )
    paths = write_report(out, outcomes, meta)
    if interrupted:
        log.warning("interrupted: partial report written to %s", paths["html"])
        raise KeyboardInterrupt
    return outcomes, paths


def _start_ray(address: str | None) -> bool:
    """Start (or join) Ray once for the whole run, so each system's sweep does not pay the start-up."""
    try:
        import ray
    except ModuleNotFoundError:
        raise InputError("backend 'ray' needs the optional extra", hint="pip install 'dressbot[ray]'") from None
    if ray.is_initialized():
        return False
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    ray.init(address=address, **kwargs) if address else ray.init(**kwargs)
    return True


def exit_code(outcomes: Sequence[SectionOutcome]) -> int:
    """0 unless a present section failed (missing sections do not fail the run)."""
    return 1 if any(o.status == "failed" for o in outcomes) else 0
