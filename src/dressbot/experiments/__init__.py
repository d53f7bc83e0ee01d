"""Trial runner (seeded; local process pool; optional Ray backend), trial tables and reports."""

from dressbot.experiments.runner import TrialResult, TrialSpec, run_trials

__all__ = ["TrialResult", "TrialSpec", "run_trials"]
