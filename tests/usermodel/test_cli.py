"""``dressbot usermodel fit``: CSV parsing, JSON output, bad files."""

import json

import numpy as np
import pytest

from dressbot.cli.main import main
from dressbot.core.errors import InputError
from dressbot.usermodel.cli import read_samples_csv


def _write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_fit_json_with_header(tmp_path, capsys):
    rng = np.random.default_rng(0)
    X = np.concatenate([rng.normal(0, 0.02, (200, 3)), rng.normal(0.5, 0.02, (100, 3))])
    p = _write(tmp_path, "x,y,z\n" + "\n".join(",".join(f"{v:.6f}" for v in r) for r in X))
    assert main(["usermodel", "fit", str(p), "--k-min", "1", "--k-max", "6", "--seed", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_components"] == 2 and out["n_samples"] == 300
    assert sorted(np.round(out["weights"], 1).tolist()) == [0.3, 0.7]
    assert np.array(out["covariances"]).shape == (2, 3, 3)
    assert set(out["regions"]) <= {"with_difficulty", "without_difficulty"}


def test_csv_without_header(tmp_path):
    X = read_samples_csv(_write(tmp_path, "1,2\n3,4\n5,6\n"))
    np.testing.assert_array_equal(X, [[1, 2], [3, 4], [5, 6]])


@pytest.mark.parametrize("text, match", [
    ("", "no rows"),
    ("a,b\n", "only a header"),
    ("1,2\n3\n", "columns"),
    ("1,2\n3,x\n", "line 2, column 2: .x. is not a number"),
    ("1,2\nnan,3\n", "NaN"),
])
def test_bad_files_rejected(tmp_path, text, match):
    with pytest.raises(InputError, match=match):
        read_samples_csv(_write(tmp_path, text))


def test_missing_file_exits_nonzero_with_one_line(tmp_path, capsys):
    assert main(["usermodel", "fit", str(tmp_path / "none.csv")]) == 1
    err = capsys.readouterr().err
    assert "no such file" in err and "Traceback" not in err
