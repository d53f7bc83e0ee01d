"""Episode file format: round trips, compression, versioning and input checks."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import mujoco
import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.experiments.episode import (
    FORMAT,
    VERSION,
    EpisodeRecorder,
    Segment,
    episode_bytes_summary,
    load_episode,
)
from dressbot.robots import get_robot


def _image(step: int) -> np.ndarray:
    img = np.zeros((48, 64, 3), np.uint8)
    img[:, : 4 + step % 60] = (200, 30, 30)  # a red band growing with the step
    return img


def _record(tmp_path: Path, steps: int = 50) -> tuple[Path, EpisodeRecorder, list[np.ndarray]]:
    xml = get_robot("baxter").mjcf()
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    joints = ["left_s0", "left_s1", "left_e0"]
    rec = EpisodeRecorder(
        joint_names=joints,
        segments={
            "glove.thumb": ("garment", (0.9, 0.5, 0.1, 1.0)),
            "hand.palm": ("body", (0.8, 0.7, 0.6, 1.0)),
        },
        force_names=["left", "right"],
        camera_names=["torso_rgbd"],
        mjcf=xml,
        meta={"task": "test", "seed": 7},
        image_every=5,
    )
    qposes = []
    for k in range(steps):
        data.qpos[:] = 0.01 * k
        data.time = 0.02 * (k + 1)
        qposes.append(np.array(data.qpos))
        rec.record_mujoco(
            model, data,
            segments={"glove.thumb": Segment((0, 0, 1.0), (0.1 * k, 0, 1.0), 0.012),
                      **({"hand.palm": ((0, 0, 0.9), (0, 0.1, 0.9), 0.04)} if k % 2 == 0 else {})},
            forces_n={"left": (0.0, 0.0, -0.1 * k)},
            state="align" if k < 30 else "pull", primitive="catch_fold" if k >= 40 else None,
            images={"torso_rgbd": _image(k)},
        )
    rec.event(0.5, "fold_detected", "thumb")
    return rec.save(tmp_path / "t.episode.npz"), rec, qposes


def test_round_trip_of_every_channel(tmp_path: Path) -> None:
    path, rec, qposes = _record(tmp_path)
    ep = load_episode(path)
    assert len(ep) == 50 and ep.meta == {"task": "test", "seed": 7}
    assert ep.header["format"] == FORMAT and ep.header["version"] == VERSION
    np.testing.assert_allclose(ep.time_s, 0.02 * np.arange(1, 51))
    np.testing.assert_allclose(ep.qpos, np.stack(qposes), rtol=1e-6)
    model = mujoco.MjModel.from_xml_string(ep.mjcf)  # the scene rebuilds from the file alone
    assert model.nq == ep.qpos.shape[1]
    f = ep.frame(33)
    assert f.q_rad == pytest.approx({"left_s0": 0.33, "left_s1": 0.33, "left_e0": 0.33}, rel=1e-6)
    assert f.state == "pull" and f.primitive == ""
    assert ep.frame(45).primitive == "catch_fold" and ep.frame(3).state == "align"
    a, b, r = f.segments["glove.thumb"]
    np.testing.assert_allclose(b, (3.3, 0, 1.0), rtol=1e-6)
    assert r == pytest.approx(0.012)
    assert "hand.palm" not in f.segments and "hand.palm" in ep.frame(32).segments  # given every 2nd step
    assert set(f.forces_n) == {"left"}  # "right" never given: absent, not zero
    np.testing.assert_allclose(f.forces_n["left"], (0, 0, -3.3), rtol=1e-6)
    assert ep.events == [(0.5, "fold_detected", "thumb")]
    np.testing.assert_array_equal(ep.image_steps("torso_rgbd"), np.arange(0, 50, 5))
    img = ep.image("torso_rgbd", 12)  # latest stored at or before step 12: step 10
    assert img is not None and img.shape == (48, 64, 3)
    assert np.abs(img.astype(int) - _image(10)).mean() < 6  # JPEG, lossy but close
    assert img[:, 20, 0].mean() < 60 and img[:, 5, 0].mean() > 150
    assert ep.frame(-1).index == 49


def test_file_is_compressed_and_pickle_free(tmp_path: Path) -> None:
    path, _, _ = _record(tmp_path, steps=200)
    sizes = episode_bytes_summary(path)
    with zipfile.ZipFile(path) as zf:
        raw = sum(i.file_size for i in zf.infolist())
        assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in zf.infolist())
    assert sum(sizes.values()) < raw
    np.load(path, allow_pickle=False)  # loads without pickle


def test_newer_version_and_foreign_files_are_rejected(tmp_path: Path) -> None:
    path, _, _ = _record(tmp_path, steps=3)
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(arrays["header"].tobytes())
    header["version"] = VERSION + 1
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), np.uint8)
    np.savez_compressed(tmp_path / "future.npz", **arrays)
    with pytest.raises(InputError, match="newer than this reader"):
        load_episode(tmp_path / "future.npz")
    np.savez_compressed(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(InputError, match="no header"):
        load_episode(tmp_path / "other.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="not a dressbot episode"):
        load_episode(tmp_path / "junk.npz")
    with pytest.raises(InputError, match="no such file"):
        load_episode(tmp_path / "missing.npz")


def test_recorder_checks_its_inputs() -> None:
    rec = EpisodeRecorder(joint_names=["a"], force_names=["left"], camera_names=["cam"])
    rec.record(0.1, q_rad=[0.0])
    with pytest.raises(InputError, match="must increase"):
        rec.record(0.1, q_rad=[0.0])
    with pytest.raises(InputError, match="'right' was not declared"):
        rec.record(0.2, forces_n={"right": (0, 0, 1)})
    with pytest.raises(InputError, match="shape"):
        rec.record(0.3, q_rad=[0.0, 1.0])
    with pytest.raises(InputError, match="uint8 RGB"):
        rec.record(0.4, images={"cam": np.zeros((4, 4), np.uint8)})
    with pytest.raises(InputError, match="kind"):
        EpisodeRecorder(segments={"x": ("sock", (1, 1, 1, 1))})
    with pytest.raises(InputError, match="qpos: required"):
        EpisodeRecorder(mjcf="<mujoco/>").record(0.0)
    with pytest.raises(InputError, match="nothing recorded"):
        EpisodeRecorder().save("/tmp/never.episode.npz")


def test_mocap_poses_and_force_points_round_trip_and_are_checked(tmp_path: Path) -> None:
    xml = "<mujoco><worldbody><body name='m' mocap='true'><geom size='0.1'/></body></worldbody></mujoco>"
    rec = EpisodeRecorder(force_names=["left"], mjcf=xml)
    with pytest.raises(InputError, match="both or neither"):
        rec.record(0.0, qpos=[], mocap_pos=[[0.0, 0.0, 0.0]])
    assert len(rec) == 0  # a rejected step records nothing
    rec.record(0.0, qpos=[], mocap_pos=[[0.0, 0.0, 1.0]], mocap_quat=[[1.0, 0.0, 0.0, 0.0]],
               forces_n={"left": [1.0, 0.0, 0.0]}, force_at_m={"left": [0.1, 0.2, 0.3]})
    with pytest.raises(InputError, match="required at every step"):
        rec.record(0.1, qpos=[])
    with pytest.raises(InputError, match="expected 1 mocap"):
        rec.record(0.1, qpos=[], mocap_pos=np.zeros((2, 3)), mocap_quat=np.zeros((2, 4)))
    rec.record(0.1, qpos=[], mocap_pos=[[0.0, 0.5, 1.0]], mocap_quat=[[1.0, 0.0, 0.0, 0.0]])
    ep = load_episode(rec.save(tmp_path / "m.episode.npz"))
    assert ep.header["nmocap"] == 1
    np.testing.assert_allclose(ep.frame(1).mocap_pos, [[0.0, 0.5, 1.0]])
    np.testing.assert_allclose(ep.frame(0).force_at_m["left"], [0.1, 0.2, 0.3], atol=1e-7)
    assert ep.frame(1).force_at_m == {}  # not given: NaN, shown as absent
    import os

    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "m.episode.npz").stat().st_mode & 0o777 == 0o666 & ~umask  # as an ordinary file
