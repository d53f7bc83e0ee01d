"""``dressbot reproduce``: run every system's experiments and write one report.

Each system ``key`` provides ``dressbot.tasks.<key>.report.build_section(profile, out_dir, progress)``.
At the full profile, the glove and T-shirt sections also get their flex-cloth subset
(:mod:`dressbot.experiments.flex_subset`, which loads each system's ``tasks.<key>.flex_subset`` by name).
They are imported lazily, one at a time: a system whose report module is not in this build is shown as
"not available" (and does not fail the run); a present one that raises is shown as failed with its
error, its traceback is kept in ``<out>/<key>/error.txt``, and the run's exit status is non-zero.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import os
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
        if profile == "full" and module_name == SECTION_MODULES.get(key):  # not for a test's stand-in
            from dressbot.experiments.flex_subset import add_flex_subset

            section = add_flex_subset(section, section_dir, progress)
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


def _section_job(key: str, module_name: str, profile: Profile, out_dir: Path, progress: bool) -> SectionOutcome:
    """One section in a process of its own (:func:`_run_sections_parallel`), its trial pool kept for it."""
    with runner.use_backend("local"), runner.keep_pools():
        return run_section(key, module_name, profile, out_dir, progress)


def trial_slot_count() -> int:
    """Trials that run at once across the parallel sections (:func:`runner.trial_slots`):
    ``$DRESSBOT_TRIAL_SLOTS`` (e.g. 2: one per core), unset or 0: no limit (each section's pool runs as many
    trials as it has workers). Off by default: on this 2-core machine the shoe + jacket sections took
    266 s of CPU with two slots and 256 s without (same code, one run each), so no gain was shown."""
    env = os.environ.get("DRESSBOT_TRIAL_SLOTS", "").strip()
    if not env:
        return 0
    try:
        n = int(env)
    except ValueError:
        raise InputError(f"DRESSBOT_TRIAL_SLOTS={env!r} is not a whole number (0: no limit)") from None
    if n < 0:
        raise InputError(f"DRESSBOT_TRIAL_SLOTS={env!r} must be >= 0 (0: no limit)")
    return n


def _run_sections_parallel(keys: Sequence[str], mods: Mapping[str, str], profile: Profile, out: Path,
                           progress: bool, n_jobs: int, outcomes: list[SectionOutcome]) -> None:
    """Run the sections in ``n_jobs`` processes at once; ``outcomes`` gets them in the order of ``keys``.

    On a 2-core machine the sections' serial parts (forest training, figures, the report's re-run trials,
    a sweep step waiting for its slowest trial) then overlap with the other sections' trials. On Ctrl-C
    the finished sections are kept, the others are marked interrupted, and KeyboardInterrupt is raised.
    """
    bar = tqdm(total=len(keys), desc="reproduce", unit="paper", disable=not progress)
    # forkserver processes, one BLAS thread each (as the trial workers); their trials share the slots
    with runner.trial_slots(trial_slot_count()):
        _collect_sections(runner.new_pool(n_jobs), keys, mods, profile, out, bar, outcomes)


def _collect_sections(pool: Any, keys: Sequence[str], mods: Mapping[str, str], profile: Profile, out: Path,
                      bar: Any, outcomes: list[SectionOutcome]) -> None:
    """Submit the sections to ``pool`` and collect their outcomes (:func:`_run_sections_parallel`)."""
    from concurrent.futures import FIRST_COMPLETED, wait

    done: dict[str, SectionOutcome] = {}
    interrupted = False
    try:
        # the sections' own progress bars would write over each other: one bar, of the sections
        futs = {pool.submit(_section_job, k, mods[k], profile, out, False): k for k in keys}
        pending = set(futs)
        bar.set_postfix_str("running: " + ", ".join(keys))
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                key = futs[fut]
                try:
                    done[key] = fut.result()
                except KeyboardInterrupt:
                    interrupted = True
                except Exception as exc:  # the section process itself died
                    done[key] = SectionOutcome(key, "failed", reason=f"{type(exc).__name__}: {exc}")
                bar.update(1)
            bar.set_postfix_str("running: " + ", ".join(futs[f] for f in pending) if pending else "")
            if interrupted:
                break
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        pool.shutdown(wait=not interrupted, cancel_futures=True)
    if interrupted:
        for k in keys:
            done.setdefault(k, SectionOutcome(k, "failed", reason="interrupted (Ctrl-C); run again to resume"))
        outcomes[:] = [done[k] for k in keys]
        raise KeyboardInterrupt
    outcomes[:] = [done[k] for k in keys]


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
    jobs: int | None = 1,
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
        jobs: sections run at the same time, each in a process of its own with its own trial pool
            (``None``: all of them; 1: one after the other in this process). The local backend only (with
            Ray the sections run one after the other). Every section's numbers are the same either way:
            trials depend only on their specs, and each section writes only in its own directory.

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
    n_jobs = 1 if backend == "ray" else max(1, min(jobs or len(keys), len(keys)))
    try:
        if n_jobs > 1:
            _run_sections_parallel(keys, mods, profile, out, progress, n_jobs, outcomes)
        else:
            with runner.use_backend(backend, address), runner.keep_pools():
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
