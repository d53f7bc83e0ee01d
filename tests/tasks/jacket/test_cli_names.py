"""Unknown names at the jacket CLI (issue 15, item 7): an unknown limitation level is an error listing the
valid ones (it silently ran the naive mode before)."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from dressbot.cli.main import main
from dressbot.tasks.jacket.bench import user_name
from dressbot.usermodel.profiles import NAMESPACE, SCHEMA_VERSION
from dressbot.usermodel.store import ProfileStore


def _bench_dir(tmp_path: Path, levels: tuple[float, ...]) -> Path:
    store = ProfileStore(tmp_path / "profiles.sqlite3")
    for lv in levels:
        store.write(user_name(lv), NAMESPACE, {"models": {}}, schema_version=SCHEMA_VERSION)
    with (tmp_path / "forest.pkl").open("wb") as fh:
        pickle.dump({"not": "used"}, fh)
    return tmp_path


@pytest.mark.parametrize("mode", ["personalised", "rehabilitation"])
def test_unknown_limitation_lists_the_valid_levels(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   mode: str) -> None:
    out = _bench_dir(tmp_path, (0.25, 0.5, 1.0))
    assert main(["jacket", "run", "--mode", mode, "--limitation", "0.7", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("dressbot jacket: error: --limitation: no user model for level 0.7")
    assert err[0].endswith("valid levels: 0.25, 0.5, 1") and "Traceback" not in "".join(err)


@pytest.mark.parametrize("bad", ["nan", "1.5", "-0.1", "inf"])
def test_limitation_outside_zero_one(tmp_path: Path, capsys: pytest.CaptureFixture[str], bad: str) -> None:
    out = _bench_dir(tmp_path, (0.5,))
    assert main(["jacket", "run", "--mode", "naive", "--limitation", bad, "--out", str(out)]) == 1
    assert "expected a level in [0, 1]" in capsys.readouterr().err
