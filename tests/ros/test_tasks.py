"""Tasks on ROS (``--robot ros``): a glove trial and a shoe session against ``dressbot ros serve``.

The server is a child process on this test process's master (``Served``); the task runs in this process
through the same connector the command line installs (``dressbot.ros.tasks.connect_task``).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import replace

import numpy as np
import pytest

from ros.test_serve import Served
from sim.robot_backends import ros_available, ros_session

ros = pytest.mark.skipif(not ros_available(), reason="ROS 1 is not installed (scripts/setup.sh installs it)")

#: the glove trial: the cheapest Table I seed that runs Algorithm 1 to its end (a pulling with the caught
#: test, then "no valid action"); 8.7 s simulated
GLOVE_SEED = 3
SHOE_SCRIPT = """begin
take the blue shoe
yes
dress me
yes
extend
stop
that's ok
yes
"""


def _record(result):
    m = result.metrics
    return {"success": result.success, "terminated": m["terminated"], "final_contains": m["final_contains"],
            "sequence": [(s["primitive"], s["component"], s.get("outcome")) for s in m["sequence"]]}


@ros
@pytest.mark.slow
def test_a_glove_trial_over_ros_ends_as_in_process(tmp_path):
    """Same outcome, same primitive sequence (primitive, component, outcome), same final glove topology;
    the alignment errors within 2 mm and the trial time within 0.5 s. Tolerances: over ROS a command
    reaches the arm up to one joint-state period (10 ms) plus transport later than in process, at most
    0.5 mm of travel at the primitives' 0.05 m/s speed cap per period; 2 mm allows four such periods at
    the end of the pull, 0.5 s 25 control periods of decisions shifted by them."""
    from dataclasses import replace

    from dressbot.ros.tasks import connect_task
    from dressbot.tasks.glove.config import GloveTaskConfig
    from dressbot.tasks.glove.trial import make_scenario, run_trial
    from dressbot.tasks.remote import install_connector

    cfg = replace(GloveTaskConfig(), perception="ground_truth")
    scen = make_scenario({"scenario": "table1"}, GLOVE_SEED)
    ros_session()
    served = Served("baxter", tmp_path, scenario="glove")  # starts up in its process while the reference runs
    try:
        ref, w = run_trial("ours", scen, GLOVE_SEED, replace(cfg, robot_backend="sim"))
        w.close()
        served.wait_for_scene()
        install_connector(connect_task)
        res, world = run_trial("ours", scen, GLOVE_SEED, replace(cfg, robot_backend="ros"))
        world.close()
    finally:
        served.stop()
    assert _record(res) == _record(ref)
    assert len(ref.metrics["sequence"]) >= 1
    for k, e in ref.metrics["errors_m"].items():
        assert res.metrics["errors_m"][k] == pytest.approx(e, abs=0.002), k
    # the times between the events (step 2's IK, the two reaches; 12 s and 4 moves apart)
    t_ref = [t for t, _, _ in ref.events]
    t_res = [t for t, _, _ in res.events]
    for i in range(1, len(t_ref)):
        assert t_res[i] - t_res[0] == pytest.approx(t_ref[i] - t_ref[0], abs=0.25), res.events
    # the oracle read the served glove (counted), and the true forces came from the served world: 2 mm of
    # grasp position against the palm's 600 N/m stretch stiffness is 1.2 N
    assert res.metrics["oracle_reads"] == ref.metrics["oracle_reads"]
    for arm, f in ref.peak_force_n.items():
        assert res.peak_force_n[arm] == pytest.approx(f, abs=1.2), arm


@ros
@pytest.mark.slow
def test_a_scripted_shoe_session_runs_over_ros(tmp_path, capsys):
    """``dressbot shoe assist --robot ros --script``: the served WAM takes the blue shoe (the served
    world's gripper holds it), brings it, and releases it on "that's ok"."""
    from dressbot.cli.main import main

    script = tmp_path / "session.txt"
    script.write_text(SHOE_SCRIPT, encoding="utf-8")
    ros_session()
    served = Served("wam", tmp_path, scenario="shoe")
    try:
        served.wait_for_scene()
        code = main(["shoe", "assist", "--robot", "ros", "--ros-master", ros_session(), "--script", str(script),
                     "--store", str(tmp_path / "profiles.sqlite3"), "--json", "--no-pictures"])
    finally:
        served.stop()
    out, err = capsys.readouterr()
    assert code == 0, err
    rec = json.loads(out.strip().splitlines()[-1])
    assert rec["state"] == "finish", (rec["events"], err[-2000:])
    assert rec["delivered"] == ["blue"]
    events = [(n, d) for _, n, d in rec["events"]]
    assert ("gripper", "pick blue holding") in events
    assert ("released", "blue") in events
    assert events.index(("gripper", "pick blue holding")) < events.index(("released", "blue"))


#: the jacket trial: naive placement, limitation 0.5, seed 1, start pose from the true part labels of the
#: served head camera's frame (no forest): dressed on MuJoCo (the env equivalence seed)
JACKET_SEED = 1
#: each move of the jacket trial [s]: the protocol's 3 s. Half of it (1.5 s, 26 s of wall time instead of
#: 43 s) gave the same events in process, but over ROS on a fresh CI-like clone the faster moves ended in
#: a safety stop at step 6 where the in-process trial dressed the user (the served robot's commands arrive
#: up to a joint-state period late, and the via paths graze the skin: planned gaps down to -3 mm)
JACKET_MOVE_TIME_S = 3.0
#: the served head camera's rate [Hz]: the trial reads one frame at its start
JACKET_CAMERA_RATE_HZ = 2.0


def _jacket_record(result):
    return {"success": result.success, "events": [n for _, n, _ in result.events],
            **{k: result.metrics.get(k) for k in ("right_done", "right_segment", "slid_off", "garment_caught",
                                                  "left_done", "last_step")}}


@ros
@pytest.mark.slow
def test_a_jacket_trial_over_ros_ends_as_in_process(tmp_path):
    """The served simulator runs the scene, the jacket and the simulated user (cued by the controller after
    steps 2 and 6); the controller runs here. Same outcome, same events in the same order, same final
    garment state (right armhole segment, caught, slid off), the user's reaches within 5 mm, the events
    never earlier than in process and later only by this process's planning time (below).

    Tolerances: the served head-camera frame is a later render of the same static scene (other depth-noise
    draws), so the estimated hand and the step-2 goal move by a few mm (the start-pose estimate's error
    is 36 mm on this seed; its noise part a few mm); a command reaches the arm up to one joint-state period
    (10 ms) later than in process, on 3 s moves of ~0.3 m at most 1 mm. 5 mm covers both for the reach
    residuals. Time: the served robot's clock runs while this process computes (a real robot's does too),
    so the trial's absolute time is later by the start-pose estimate and the first plan (0.67-0.72 s
    here; in process they take no simulated time) and is not compared; between two events a move ends
    up to one control period (20 ms) later, plus the planning of each step on the running clock (before
    the user-clearance via points: 16 ms over one step, 38 ms over four; now see below)."""
    from dressbot.ros.tasks import connect_task
    from dressbot.tasks.jacket.plan import PlanConfig
    from dressbot.tasks.jacket.trial import TrialConfig, run_trial
    from dressbot.tasks.remote import install_connector

    cfg = TrialConfig(mode="naive", right_limitation=0.5, oracle_labels=True, robot="sim",
                      plan=PlanConfig(move_time_s=JACKET_MOVE_TIME_S))
    ros_session()
    served = Served("baxter", tmp_path, camera_rate=JACKET_CAMERA_RATE_HZ)  # starts up while the reference runs
    try:
        ref = run_trial(JACKET_SEED, cfg, None, None, None)
        served.wait_for_scene()
        install_connector(connect_task)
        res = run_trial(JACKET_SEED, replace(cfg, robot="ros"), None, None, None)
    finally:
        served.stop()
    assert ref.success, ref.events
    assert _jacket_record(res) == _jacket_record(ref), (res.events, res.metrics)
    for k in ("reach_residual_m", "left_reach_residual_m"):
        assert res.metrics[k] == pytest.approx(ref.metrics[k], abs=0.005), k
    # the times between the events (the steps' via points, step 2's IK, the two reaches). Each step plans
    # its motion here while the served clock runs, now with issue 12's user-clearance search for via
    # points, so how much later an event comes over ROS is this machine's planning time (step 2's via
    # search alone: 1.5 s of wall time at load 2): no tight tolerance fits it. What cannot change: no
    # event comes earlier than in process (each move takes its planned time; 2 control periods of slack
    # for a command's arrival); the upper bound, 3 s per step, only catches a stalled transport.
    t_ref = [t for t, _, _ in ref.events]
    t_res = [t for t, _, _ in res.events]
    step: list[int] = []  # the plan step each event belongs to (an event without one: the step before)
    for _, _, d in ref.events:
        m = re.search(r"step (\d+)", d)
        step.append(int(m.group(1)) if m else (step[-1] if step else 1))
    for i in range(1, len(t_ref)):
        lag_s = (t_res[i] - t_res[0]) - (t_ref[i] - t_ref[0])
        assert -0.04 <= lag_s <= 0.25 + 3.0 * (step[i] - step[0]), (i, lag_s, res.events)


#: the T-shirt trial: 0 deg, seed 1, detector at 20 N: both armholes dressed, no detection (8 s of
#: clothing after the 3 s reach on MuJoCo; the env equivalence seed)
TSHIRT_SEED = 1
#: the served Kinect's rate [Hz]: each calibration-marker move waits two frames
#: the served cameras' rate of the tests sharing one server (T-shirt Kinect, glove torso camera) [Hz]
TSHIRT_CAMERA_RATE_HZ = 10.0


@pytest.fixture(scope="module")
def served_cameras(tmp_path_factory):
    """One ``dressbot ros serve --robot baxter --camera-rate 10`` for the tests that use it (each asks for
    its own scene; one server start instead of three). It lives to the module's end: the tests using it
    come after every test that starts a Baxter server of its own."""
    from dressbot.ros.tasks import connect_task
    from dressbot.tasks.remote import install_connector

    ros_session()
    served = Served("baxter", tmp_path_factory.mktemp("served_cameras"), camera_rate=TSHIRT_CAMERA_RATE_HZ)
    try:
        served.wait_for_scene()
        install_connector(connect_task)
        yield served
    finally:
        served.stop()


@ros
def test_glove_image_perception_over_ros_equals_in_process(served_cameras):
    """A torso-camera frame served as ``sensor_msgs/Image`` (rgb8 + 32FC1, 240 x 180: the glove task's
    render size) reaches the glove's image perception (colour segmentation of every component) with the
    same skeleton as the in-process render of the same scene (Table I seed 3, before the first primitive):
    every component end within 0.5 mm, no perception fallback in either.

    Tolerance: rgb8 is the renderer's own byte per channel and the depth's float32 is what the in-process
    camera returns, so the glove's pixels are the same (measured: the skeleton identical); what differs is
    the parked arms' silhouette, settled on their servos by the time the frame is served (~3 % of the
    pixels, none of the glove's). 0.5 mm is a tenth of a pixel at the glove's distance."""
    from dressbot.tasks.glove.config import GloveTaskConfig
    from dressbot.tasks.glove.hand import make_hand
    from dressbot.tasks.glove.trial import make_scenario
    from dressbot.tasks.glove.world import GloveWorld

    cfg = replace(GloveTaskConfig(), perception="image")
    scen = make_scenario({"scenario": "table1"}, GLOVE_SEED)
    hand = make_hand()
    skeletons, fallbacks = [], []
    world = GloveWorld(hand, scen.model(hand), replace(cfg, robot_backend="sim"), GLOVE_SEED)
    try:
        skeletons.append(world.perception.skeleton())
        fallbacks.append(dict(world.perception.fallbacks))
    finally:
        world.close()
    world = GloveWorld(hand, scen.model(hand), replace(cfg, robot_backend="ros"), GLOVE_SEED)
    try:
        from dressbot.ros.camera import RosCamera

        assert isinstance(world.rig.camera, RosCamera)
        skeletons.append(world.perception.skeleton())
        fallbacks.append(dict(world.perception.fallbacks))
    finally:
        world.close()
    ref, res = skeletons
    assert set(res) == set(ref) and len(ref) == 12
    for k, p in ref.items():
        assert float(np.linalg.norm(res[k] - p)) < 0.0005, k
    assert fallbacks == [{}, {}]


@ros
@pytest.mark.slow
def test_a_tshirt_trial_over_ros_ends_as_in_process(served_cameras):
    """The served simulator runs the scene, the T-shirt and the calibration marker; the controller
    (calibration, landmarks, DMP plan, 100 Hz tracking, detector) runs here. Same outcome per arm, no
    detection in either, the same armhole events; depths within 5 mm, landmark error within 1 mm,
    calibration RMS within 0.2 mm, event times within 0.1 s, peak true force within 1 N.

    Tolerances: the Kinect's noise model is the controller's (drawn from the seed's perception stream
    here), and the served frames render the same still scene with the marker at the same points, so
    calibration and landmarks agree up to the arms' hold drift before the first command (far below a
    pixel; measured: equal); over ROS a command reaches the arm up to one joint-state period (10 ms)
    later, 1 mm at the clothing speed of ~0.1 m/s: 5 mm of depth and 0.1 s (10 control periods) of entry
    time cover five such periods; the true force against the armhole's stiffness changes by < 1 N over
    those millimetres (measured: depths within 0.05 mm, entries 4-10 ms earlier, peak forces 0.02 N)."""
    from dressbot.tasks.tshirt.execution import run_trial, skill_for
    from dressbot.tasks.tshirt.system import TShirtScenario

    sc = replace(TShirtScenario(), inclination_deg=0.0, detector_threshold_n=20.0)
    skill = skill_for(sc, "sim")
    ref = run_trial(sc, TSHIRT_SEED, skill, "sim")

    res = run_trial(sc, TSHIRT_SEED, skill, "ros")
    assert ref.success and ref.detected_s is None
    assert res.success is ref.success and res.outcome == ref.outcome and res.detected_s is None
    assert [e for _, e, _ in res.events] == [e for _, e, _ in ref.events]
    for (t, _, _), (t_ref, _, _) in zip(res.events, ref.events, strict=True):
        assert t == pytest.approx(t_ref, abs=0.1)
    for arm, d in ref.depth_m.items():
        assert res.depth_m[arm] == pytest.approx(d, abs=0.005), arm
        assert float(res.force_true_n[arm].max()) == pytest.approx(float(ref.force_true_n[arm].max()), abs=1.0), arm
    assert res.landmark_error_m == pytest.approx(ref.landmark_error_m, abs=0.001)
    assert res.calibration_rms_m == pytest.approx(ref.calibration_rms_m, abs=0.0002)


#: the T-shirt teach over ROS: a short demonstration (2 s reach, 3 s clothing part; default 3 s + 8 s) keeps
#: the test short; in process it still dresses both arms (armholes on the arms, 0.61 m deep, the tips
#: within 15 mm of the teacher's path; a 1.5 s reach is too fast for the arms: 0.14 m off)
TEACH_SHORT = {"reach_s": 2.0, "clothing_s": 3.0}


@ros
@pytest.mark.slow
def test_a_tshirt_teaching_over_ros_records_the_in_process_demonstration(served_cameras):
    """Kinesthetic teaching over ROS (a short demonstration): the served simulator's teacher guides both
    arms between its physics ticks while this process only records the tips from the joint states, as on a
    Baxter in zero-gravity mode. The recording equals the in-process one (the same recording noise is
    added to both: the same seed): the same sample times, tips within 4 mm during the reach and 2 mm
    during the clothing part (what the DMPs learn), the same armhole outcome, depths within 5 mm, the
    teacher's tracking error within 3 mm, landmarks within 1 mm.

    Tolerances: the teacher's commands are issued at the same control instants on the states of those
    instants as in process, but (1) over ROS the arms hold on their servos during the calibration (the
    marker moves take served time; in process none) and start the reach from where they settled
    (measured: 1.3 mm off at the first sample), and the joint-space reach carries that offset (2.7 mm at
    most, early in the reach); (2) the served world advances the garment after every 2 ms physics step
    (in process after each 10 ms control period), so the armholes' pull differs slightly (measured:
    under 1.3 mm in the clothing part, depths 0.2 mm, tracking error 14.6 vs 15.9 mm). Calibration and
    landmarks see the same still scene."""
    from dressbot.tasks.tshirt.execution import teach_run
    from dressbot.tasks.tshirt.system import TShirtScenario

    base = TShirtScenario()
    sc = replace(base, teacher=replace(base.teacher, **TEACH_SHORT))
    ref = teach_run(sc, 0, "sim")

    res = teach_run(sc, 0, "ros")
    n = int(round((TEACH_SHORT["reach_s"] + TEACH_SHORT["clothing_s"]) * sc.teacher.rate_hz)) + 1
    assert len(ref.demo.t_s) == n
    np.testing.assert_array_equal(res.demo.t_s, ref.demo.t_s)
    assert res.robot == "ros" and res.outcome == ref.outcome
    n_reach = int(round(TEACH_SHORT["reach_s"] * sc.teacher.rate_hz))
    for arm in ref.demo.p:
        diff = np.linalg.norm(res.demo.p[arm] - ref.demo.p[arm], axis=1)
        assert float(diff[:n_reach].max()) < 0.004, (arm, float(diff[:n_reach].max()))
        assert float(diff[n_reach:].max()) < 0.002, (arm, float(diff[n_reach:].max()))
        assert res.depth_m[arm] == pytest.approx(ref.depth_m[arm], abs=0.005), arm
        for k in ("wrist", "shoulder"):
            np.testing.assert_allclose(res.demo.landmarks[arm][k], ref.demo.landmarks[arm][k], atol=0.001)
    assert res.tracking_error_m == pytest.approx(ref.tracking_error_m, abs=0.003)


def test_robot_ros_without_a_master_is_a_one_line_error(monkeypatch, capsys):
    from dressbot.cli.main import main

    monkeypatch.delenv("ROS_MASTER_URI", raising=False)
    assert main(["glove", "run", "--robot", "ros", "--seed", "3"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0] == "dressbot glove: error: --robot ros: no ROS master given"
    assert err[1].startswith("hint: pass --ros-master http://HOST:PORT or set ROS_MASTER_URI")
    assert main(["shoe", "assist", "--robot", "ros", "--script", "x.txt"]) == 1
    assert "no ROS master given" in capsys.readouterr().err
    for cmd in (["run", "--mode", "naive"], ["bench", "--profile", "tiny"]):
        assert main(["jacket", *cmd, "--robot", "ros"]) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert err[0] == "dressbot jacket: error: --robot ros: no ROS master given", err
    for cmd in (["run", "--no-pictures"], ["teach"], ["bench", "--profile", "tiny"]):
        assert main(["tshirt", *cmd, "--robot", "ros"]) == 1
        assert capsys.readouterr().err.splitlines()[0] == "dressbot tshirt: error: --robot ros: no ROS master given"


@ros
def test_robot_ros_with_an_unreachable_master_is_a_one_line_error(capsys, monkeypatch):
    from dressbot.cli.main import main
    from dressbot.ros.master import free_port

    uri = f"http://127.0.0.1:{free_port()}"
    # the command sets $ROS_MASTER_URI for its process; restore it, or this process's later ROS clients
    # (the conformance suite) would look for their node on the unreachable master
    monkeypatch.setenv("ROS_MASTER_URI", os.environ.get("ROS_MASTER_URI", uri))
    assert main(["glove", "run", "--robot", "ros", "--ros-master", uri, "--seed", "3", "--no-pictures"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) <= 2
    assert uri in err[0]
