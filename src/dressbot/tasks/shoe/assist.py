"""Interactive and scripted use of the assistant against the simulated scene (``dressbot shoe assist``).

A line is either a command to the robot or an action of the simulated user in front of it:

=====================  ==========================================================================
``take the blue shoe``  a command by typed text (any Table II sentence; same tags as by voice)
``wav FILE.wav``        a command spoken in a WAV file (any rate/channels), through the recogniser
``say TEXT``            TEXT synthesised with espeak-ng and recognised (a voice round trip)
``point COLOR``         the user points at a shoe (held until ``lower``)
``lower``               the user lowers the arm
``extend`` / ``withdraw``  the user extends / withdraws the right leg (1.5 s)
``wait SECONDS``        time passes (skeleton frames keep coming at 10 Hz)
``abort!`` / ``stop!``  an abort/stop request from outside (as the viewer's button)
``after SECONDS TEXT``  the command TEXT is heard SECONDS from now on the session clock, whatever the
                        robot does then (e.g. ``after 1.5 stop`` before ``yes`` stops the pick 1.5 s in)
``# ...``               a comment
=====================  ==========================================================================

Commands that pick a shoe, move towards the person or release the shoe are read back ("the red shoe,
shall I take it?") and run on ``yes`` (or ``that's ok``); ``no`` cancels them (docs/shoe.md).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.errors import InputError
from dressbot.core.rng import substream
from dressbot.hri.grammar import COLORS, Command, parse_text
from dressbot.tasks.shoe.backends import ShoeBackend, SimShoeBackend
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.dialogue import HeardCommand, ScriptedCommands
from dressbot.tasks.shoe.fsm import DecisionModule, State
from dressbot.tasks.shoe.participants import Participant, SimulatedUser
from dressbot.tasks.shoe.session import AssistantSession

log = logging.getLogger(__name__)


def neutral_participant(name: str = "user") -> Participant:
    """A participant without pointing bias, for interactive sessions."""
    return Participant(pid=0, group=1, order=("speech", "pointing"), voice="en-us", rate_wpm=160, pitch=50,
                       snr_db=30.0, bias_rad=0.0, gain=1.0, scatter_rad=0.0, preferred_dxy_m=0.4,
                       preferred_dz_m=0.5, placement_sd_m=0.01, reaction_median_s=0.8, seed=0)


#: longest ``wait`` of a script line [s]
MAX_WAIT_S = 600.0


#: what each state means to the user (shown beside the paper's state name)
STATE_HINTS: dict[State, str] = {
    State.STOP: "waiting for an instruction",
    State.PICK: "holding the {shoe} shoe",
    State.WAIT_POSTURE: "extend your right foot",
    State.FOLLOW: "following your foot",
    State.WAIT_FINISH: "put your foot in, then say that's ok",
    State.FINISH: "shoe released",
    State.POINTING: "calibrating pointing",
}


def status_text(fsm: DecisionModule) -> str:
    """The task's state as shown to a user: the paper's name and what it means; the initial ``abort``
    state (home, task not started) reads ``idle``; a pending read-back is named."""
    if fsm.state is State.ABORT:
        text = "idle (say begin)"
    else:
        text = f"{fsm.state.value} ({STATE_HINTS[fsm.state].format(shoe=fsm.holding or 'no')})"
    if fsm.pending is not None:
        text += ", waiting for yes or no"
    return text


@dataclass
class LineResult:
    """What one line did: the input, what the recogniser heard (if any), the state after it (the FSM's
    name, and as shown to the user)."""

    line: str
    heard: str | None
    tag: str | None
    state: str
    status: str = ""


class ScriptRunner:
    """Runs assist lines against a session and a simulated user's body.

    Args:
        session: the assistant session.
        seed: seed of the simulated user's skeleton noise.
        recognizer: speech recogniser for ``wav``/``say`` lines (created lazily when None).
        backend: the session's robot backend; the MuJoCo one shows the simulated user's pose.
    """

    def __init__(self, session: AssistantSession, seed: int = 0, recognizer: Any = None,
                 backend: ShoeBackend | None = None) -> None:
        self.session = session
        self.user = SimulatedUser(neutral_participant(), {}, session.config, substream(seed, "assist"),
                                  tracker_seed=seed)
        self._recognizer = recognizer
        self.backend = backend
        self.user.pass_time(session, 0.2)
        self._pose_world()

    def _pose_world(self) -> None:
        """Show the simulated user's pose in the MuJoCo world (when there is one)."""
        if self.backend is not None:
            self.backend.pose_user(self.user.body.qpos_dict(self.user.q))

    def pass_time(self, dt_s: float) -> None:
        """The user waits ``dt_s`` (skeleton frames keep coming; the session hears its command source)."""
        self.user.pass_time(self.session, dt_s)
        self._pose_world()

    def recognizer(self) -> Any:
        if self._recognizer is None:
            from dressbot.hri.speech import SpeechRecognizer

            self._recognizer = SpeechRecognizer()
        return self._recognizer

    def _command(self, cmd: Command | None, heard: str, confidence: float | None = None) -> None:
        self.session.handle_command(cmd, heard=heard, confidence=confidence)
        self.user.pass_time(self.session, 0.1)

    def _schedule(self, rest: str) -> str | None:
        """``after SECONDS TEXT``: TEXT is heard SECONDS from now (on the session clock); returns its tag."""
        delay, _, text = rest.strip().partition(" ")
        try:
            dt = float(delay)
        except ValueError:
            raise InputError(f"after: expected seconds then a command, got {rest.strip()!r}") from None
        if not 0.0 <= dt <= MAX_WAIT_S:
            raise InputError(f"after: expected 0 to {MAX_WAIT_S:g} seconds, got {delay!r}")
        if not text.strip():
            raise InputError("after: expected a command after the seconds")
        src = self.session.commands
        if src is None:
            src = self.session.commands = ScriptedCommands()
        if not isinstance(src, ScriptedCommands):
            raise InputError("after: this session already listens to another command source")
        cmd = parse_text(text)
        src.add(HeardCommand(self.session.now_s() + dt, cmd, text))
        return cmd.tag if cmd is not None else None

    def run_line(self, line: str) -> LineResult | None:
        """Execute one line (None for blank lines and comments)."""
        text = line.strip()
        if not text or text.startswith("#"):
            return None
        word, _, rest = text.partition(" ")
        word = word.lower()
        s = self.session
        heard: str | None = None
        tag: str | None = None
        if word == "wav":
            rec = self.recognizer().recognize_file(Path(rest.strip()))
            heard, tag = rec.text, rec.tag
            self._command(parse_text(rec.text) if rec.accepted else None, rec.text, getattr(rec, "confidence", None))
        elif word == "say":
            from dressbot.hri.tts import synthesize

            rec = self.recognizer().recognize(synthesize(rest))
            heard, tag = rec.text, rec.tag
            self._command(parse_text(rec.text) if rec.accepted else None, rec.text, getattr(rec, "confidence", None))
        elif word == "point":
            color = rest.strip().lower()
            if color not in COLORS:
                raise InputError(f"point: {color!r} is not one of {', '.join(COLORS)}")
            self.user.point_at(np.array(s.config.scene.shoe_positions()[color]))
            self.user.pass_time(s, 1.0)
        elif word == "lower":
            self.user.lower_arm()
            self.user.pass_time(s, 0.5)
        elif word == "extend":
            self.user.pass_time(s, self.user.LEG_MOVE_S, leg_to=1.0)
        elif word == "withdraw":
            self.user.pass_time(s, self.user.LEG_MOVE_S, leg_to=0.0)
        elif word == "wait":
            try:
                dt = float(rest)
            except ValueError:
                raise InputError(f"wait: expected seconds, got {rest!r}") from None
            if not 0.0 <= dt <= MAX_WAIT_S:  # also rejects NaN and inf (an endless wait)
                raise InputError(f"wait: expected 0 to {MAX_WAIT_S:g} seconds, got {rest.strip()!r}")
            self.user.pass_time(s, dt)
        elif word == "after":
            tag = self._schedule(rest)
        elif text.lower() in ("abort!", "stop!"):
            (s.request_abort if text.lower() == "abort!" else s.request_stop)()
            s.poll()
        else:
            cmd = parse_text(text)
            tag = cmd.tag if cmd is not None else None
            self._command(cmd, text)
        self._pose_world()
        return LineResult(text, heard, tag, s.state.value, status_text(s.fsm))

    def run_script(self, path: str | Path, on_line: Callable[[LineResult], None] | None = None) -> list[LineResult]:
        """Run every line of a script file."""
        p = Path(path)
        try:
            lines = p.read_bytes().decode("utf-8").splitlines()
        except OSError as exc:
            raise InputError(f"{p}: cannot read the script ({exc.strerror})") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"{p}: not a text script (not UTF-8 at byte {exc.start})") from None
        out = []
        for i, line in enumerate(lines):
            try:
                r = self.run_line(line)
            except InputError as exc:
                raise InputError(f"{p}:{i + 1}: {exc}") from None
            if r is not None:
                out.append(r)
                if on_line is not None:
                    on_line(r)
        return out


def make_session(user: str | None, store_path: str | None, echo: Callable[[str], None] | None,
                 silent: bool, config: AssistConfig | None = None, rendered_shoes: bool = False,
                 robot: str = "sim") -> tuple[AssistantSession, ShoeBackend]:
    """A session with the profile store (if a user is named), the robot's voice and a WAM.

    Args:
        rendered_shoes: with the kinematic WAM, locate the shoes by HSV on a rendered Kinect 1 frame
            (once; else the configured positions).
        robot: ``"sim"``: the WAM in the MuJoCo scene (IK + joint moves, grasp welds the shoe), the shoes
            located by HSV on a fresh Kinect 1 frame at every request (a held shoe is then unavailable);
            ``"kinematic"``: the kinematic WAM (same task code, no arm dynamics, no world).

    Returns:
        (session, backend) — the backend's ``robot`` is the protocol robot the session drives.
    """
    from dressbot.hri.tts import Speaker
    from dressbot.tasks.shoe.backends import make_backend
    from dressbot.usermodel.store import ProfileStore

    cfg = config or AssistConfig()
    store = ProfileStore(store_path) if user else None
    backend = make_backend(robot, cfg)
    shoes = None
    if isinstance(backend, SimShoeBackend):
        shoes = live_shoe_source(backend, cfg)
    elif rendered_shoes:
        shoes = rendered_shoe_source(cfg)
    session = AssistantSession(cfg, robot=backend.motion, shoes=shoes, speaker=Speaker(silent=silent, echo=echo),
                               store=store, user=user)
    return session, backend


def live_shoe_source(backend: SimShoeBackend, cfg: AssistConfig) -> Callable[[], dict[str, Any]]:
    """Shoe positions from the HSV recogniser on the current Kinect 1 frame of the MuJoCo scene."""
    from dressbot.perception.shoes import ShoeRecognitionConfig, available_shoes, recognize_markers

    cam = backend.robot.sim.world.camera("kinect1")
    T = backend.scene.T_robot_camera("kinect1")
    rc = ShoeRecognitionConfig(platform_h_m=cfg.scene.platform_h_m, marker_height_m=cfg.scene.ribbon_height_m)

    def source() -> dict[str, Any]:
        return available_shoes(recognize_markers(cam.rgb(), cam.depth(), cam.K, T, rc))

    return source


def rendered_shoe_source(cfg: AssistConfig) -> Callable[[], dict[str, Any]]:
    """Shoe positions from the HSV recogniser on a rendered Kinect 1 frame of the MuJoCo scene."""
    from dressbot.perception.shoes import ShoeRecognitionConfig, available_shoes, recognize_markers
    from dressbot.tasks.shoe.backends import settled_scene

    scene, robot = settled_scene(cfg)
    cam = robot.sim.world.camera("kinect1")
    T = scene.T_robot_camera("kinect1")
    rc = ShoeRecognitionConfig(platform_h_m=cfg.scene.platform_h_m, marker_height_m=cfg.scene.ribbon_height_m)
    cache: dict[str, Any] = {}

    def source() -> dict[str, Any]:
        if not cache:  # the platform does not change in the kinematic session: render once
            det = recognize_markers(cam.rgb(), cam.depth(), cam.K, T, rc)
            cache.update(available_shoes(det))
        return dict(cache)

    return source
