"""``dressbot usermodel``: fit a Figueiredo-Jain movement-space model to samples in a CSV file."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from dressbot.core.errors import InputError
from dressbot.core.io import dumps_json
from dressbot.usermodel.fj_gmm import FigueiredoJainGMM
from dressbot.usermodel.regions import component_regions


def read_samples_csv(path: str | Path) -> np.ndarray:
    """Samples from a CSV file: one sample per row, numeric columns, an optional header row.

    Raises:
        InputError: missing/empty file, ragged rows, non-numeric or non-finite cells.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file", hint="give a CSV file with one sample per row")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a UTF-8 text (CSV) file") from None
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{p}: the file holds no rows")

    def numeric(row: list[str]) -> bool:
        try:
            [float(c) for c in row]
        except ValueError:
            return False
        return True

    if not numeric(rows[0]):
        rows = rows[1:]  # header row
    if not rows:
        raise InputError(f"{p}: only a header row, no samples")
    ncol = len(rows[0])
    data = np.empty((len(rows), ncol))
    for i, row in enumerate(rows):
        line = i + 2 if len(rows) != len(text.splitlines()) else i + 1
        if len(row) != ncol:
            raise InputError(f"{p}: row {line} has {len(row)} columns, expected {ncol}")
        try:
            data[i] = [float(c) for c in row]
        except ValueError:
            raise InputError(f"{p}: row {line} has a non-numeric cell: {row}") from None
    if not np.all(np.isfinite(data)):
        raise InputError(f"{p}: NaN or infinite values in the samples")
    return data


def _fit(args: argparse.Namespace) -> int:
    X = read_samples_csv(args.data)
    gmm = FigueiredoJainGMM(k_min=args.k_min, k_max=args.k_max, tol=args.tol, random_state=args.seed).fit(X)
    out = {
        "n_samples": int(X.shape[0]),
        "n_features": int(X.shape[1]),
        "n_components": gmm.n_components_,
        "weights": gmm.weights_,
        "means": gmm.means_,
        "covariances": gmm.covariances_,
        "regions": [r.value for r in component_regions(gmm.weights_)],
        "mml": gmm.mml_,
        "seed": args.seed,
    }
    if args.json:
        print(dumps_json(out))
    else:
        n, d = X.shape
        print(f"{n} samples of {d} features -> K = {gmm.n_components_} (MML {gmm.mml_:.2f})")
        for k, (w, mu, r) in enumerate(zip(gmm.weights_, gmm.means_, out["regions"], strict=True)):
            print(f"  component {k}: weight {w:.3f}  mean {np.array2string(mu, precision=4)}  {r}")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``usermodel`` sub-commands."""
    sub = parser.add_subparsers(dest="usermodel_command")
    fit = sub.add_parser("fit", help="fit a Figueiredo-Jain GMM to the samples of a CSV file")
    fit.add_argument("data", help="CSV file: one sample per row, numeric columns, optional header row")
    fit.add_argument("--k-min", type=int, default=1, help="smallest number of components (default 1)")
    fit.add_argument("--k-max", type=int, default=10, help="initial number of components (default 10)")
    fit.add_argument("--tol", type=float, default=1e-4, help="relative MML convergence tolerance")
    fit.add_argument("--seed", type=int, default=0, help="random seed of the initialisation")
    fit.add_argument("--json", action="store_true", help="print the fitted model as JSON")
    fit.set_defaults(func=_fit)
