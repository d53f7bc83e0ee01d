"""Issue 16 item 3: a bench user's profile is learned from all of the user's recorded motions (A-D), not
Motion A only. The camera and the forest are replaced by stand-ins that tag each frame with its motion."""

import pickle
from types import SimpleNamespace

import numpy as np

from dressbot.experiments.runner import TrialSpec
from dressbot.tasks.jacket import bench
from dressbot.tasks.jacket.motions import MOTIONS
from dressbot.usermodel.profiles import NAMESPACE, SCHEMA_VERSION
from dressbot.usermodel.store import ProfileStore


def test_every_profile_records_all_four_motions():
    assert all(p.motions == MOTIONS for p in bench.TRIALS.values())
    assert tuple(MOTIONS) == ("A", "B", "C", "D")


def test_record_user_fits_the_profile_on_frames_of_every_motion(tmp_path, monkeypatch):
    asked: list[str] = []
    rng = np.random.default_rng(0)

    def frames(cfg):  # stand-in camera: each motion's frames put the right hand around its own centre
        asked.append(cfg.motion)
        centre = np.array([0.1 * (MOTIONS.index(cfg.motion) + 1), 0.0, 0.0])
        for _ in range(cfg.n_frames):
            yield SimpleNamespace(depth_m=centre + rng.normal(0.0, 0.005, 3), label=None), None

    class Estimator:  # stand-in forest estimate: the 8 part centres, the right hand (index 7) from the frame
        def __init__(self, *args):
            pass

        def estimate(self, depth):
            p = np.zeros((8, 3))
            p[:, 1] = np.arange(8)
            p[7] = depth
            return SimpleNamespace(p_robot_m=p)

    monkeypatch.setattr(bench, "generate_frames", frames)
    monkeypatch.setattr(bench, "UpperBodyPoseEstimator", Estimator)
    monkeypatch.setattr(bench, "calibrate_head", lambda cam, size: None)
    forest = tmp_path / "forest.pkl"
    forest.write_bytes(pickle.dumps(None))
    store = tmp_path / "profiles.sqlite3"
    spec = TrialSpec("jacket.user", "record", 7, {"limitation": 0.5, "study": 3, "motions": list(MOTIONS),
                                                   "frames": 40, "oracle": False, "forest_path": str(forest),
                                                   "store_path": str(store)})
    res = bench.record_user(spec)
    assert asked == list(MOTIONS)
    assert res.metrics["frames"] == 40  # 10 per motion
    hist = np.array(ProfileStore(store).read(bench.user_name(0.5, 3), NAMESPACE, schema_version=SCHEMA_VERSION)
                    .payload["history"], dtype=float)
    hand_x = np.round(hist[:, 7, 0], 1)
    assert sorted(set(hand_x.tolist())) == [0.1, 0.2, 0.3, 0.4]  # frames of A, B, C and D in the fit
