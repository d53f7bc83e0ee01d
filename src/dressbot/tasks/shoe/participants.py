"""Simulated participants of the seed 002 user study (§IV-B) and the user that acts them out.

Each participant has a stated, seeded set of personal traits (:class:`Participant`): a body (stature,
dominant eye) and a pointing strategy (aiming origin between shoulder and eye, reach, motor scatter;
``tasks.shoe.gesture``), a speaking style (espeak-ng voice, rate, pitch and the room's signal-to-noise
ratio, so every command goes through the real recogniser) with near misses, remarks and repetitions, a
preferred delivery offset and foot-placement precision (``tasks.shoe.shoe_fit``), and reaction times.
The paper reports none of these values; the distributions, their sources and the dates they were fixed
are in docs/shoe.md, all fixed before the study was run.

:class:`SimulatedUser` drives an :class:`~dressbot.tasks.shoe.session.AssistantSession`: it poses the
seated body model (``dressbot.humans.SeatedUser``), streams its Kinect 2 skeleton through the simulated
tracker at 10 Hz, speaks prepared renditions of its utterances and reacts to the robot's state.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.core.rng import child_seeds, make_rng, substream
from dressbot.core.transforms import make_transform
from dressbot.hri.grammar import command_for_tag
from dressbot.perception.skeleton_tracking import SkeletonTracker, TrackingConfig
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.fsm import State
from dressbot.tasks.shoe.scene import kinect2_config

F64 = NDArray[np.float64]

#: twelve espeak-ng voices (language + variant) for the twelve participants
VOICES: tuple[str, ...] = (
    "en-us", "en-us+f3", "en-gb", "en-gb+f2", "en-gb-scotland", "en-gb-x-rp",
    "en-029", "en-us-nyc", "en-gb-x-gbclan", "en-us+m3", "en-gb-x-gbcwmd+f4", "en-us+f5",
)

#: utterances every participant needs; personalisation adds :data:`PERSONALIZATION_UTTERANCES`
TASK_UTTERANCES: tuple[str, ...] = (
    "begin", "take the blue shoe", "take the green shoe", "take this shoe", "dress me", "stop", "that's ok",
)
PERSONALIZATION_UTTERANCES: tuple[str, ...] = (
    "calibrate pointing", "move forward", "move back", "move up", "move down",
)
#: what a participant who half-remembers the grammar says instead of a command (issue 15 item 6; our
#: choice of phrases: a filler word, a synonym, a plural, a politeness word; none is a Table II sentence)
NEAR_MISS_OF: dict[str, str] = {
    "begin": "let's begin",
    "take the blue shoe": "take the blue one",
    "take the green shoe": "give me the green shoe",
    "take this shoe": "take that shoe",
    "dress me": "dress me please",
    "stop": "stop there",
    "that's ok": "that's fine",
    "calibrate pointing": "calibrate",
    "move forward": "move it forward",
    "move back": "move backward a bit",
    "move up": "move higher",
    "move down": "move it down",
}
#: out-of-grammar remarks (our choice): said before the intended command, which follows
OUT_OF_GRAMMAR: tuple[str, ...] = ("is it ready", "what do I do now", "hold on")


@dataclass(frozen=True)
class ParticipantModel:
    """Distributions the participants are drawn from (all chosen; see docs/shoe.md).

    Attributes:
        male_fraction: probability that a participant is male (the paper's sample: 8 of 12).
        stature_male_m, stature_female_m: stature mean and SD [m] (British adults 19-65, Pheasant &
            Haslegrave, *Bodyspace*, 3rd ed., 2006: 1740 (70) and 1610 (62) mm); the body is the 50th
            percentile male scaled to the stature (``BodySize.from_stature``).
        right_eye_dominant: probability of a right dominant eye (~2/3; Bourassa, McManus & Bryden,
            Laterality 1:5, 1996).
        eye_weight_range: the pointing strategy, where the aiming line starts between the shoulder (0)
            and the eye (1) (``tasks.shoe.gesture``); our choice: uniform over the whole range (no
            published distribution for seated pointing at near targets).
        reach_fraction_range: shoulder->fingertip distance as a fraction of the arm (our choice: a nearly
            straight arm; seed 002 §III-A: the seated position restricts the gesture).
        pointing_scatter_range_deg: range of the per-gesture azimuth/elevation motor scatter SD [deg]
            (our choice, of the order of the ~3 deg pointing biases measured by Bangerter & Oppenheimer,
            Gesture 6:85, 2006).
        rate_range_wpm: speaking rate range [words/min].
        snr_range_db: room signal-to-noise ratio range [dB].
        preferred_dxy_range_m, preferred_dz_range_m: preferred delivery offsets [m]; centred near the
            paper's default (0.4, 0.5), which "was empirically obtained from the test trials" (§II-C7),
            within the adjustment limits (d_z <= 0.5).
        comfort_tolerance_m: offset error a participant accepts when adjusting [m].
        placement_sd_range_m: foot-placement (motor) error SD per axis where the toe crosses the shoe's
            rim, at the preferred position [m].
        placement_growth_m: mismatch at which the placement SD doubles [m]; whether the foot goes in is
            then geometry (``tasks.shoe.shoe_fit``).
        foot_speed_m_s: speed of the foot moving to the shoe [m/s].
        reaction_median_range_s: range of the per-participant median reaction time [s].
        reaction_log_sd: log-normal SD of single reaction times.
        stop_timing_sd_s: SD of the error in anticipating when to say "stop" while adjusting [s].
        near_miss_rate: probability that a command is first said as its near-miss variant
            (:data:`NEAR_MISS_OF`), then as the command (our choice; no published rate for this task).
        out_of_grammar_rate: probability that a command is preceded by an out-of-grammar remark
            (:data:`OUT_OF_GRAMMAR`) (our choice).
        repetition_rate: probability that a command is said twice in a row, the second time without
            waiting for the robot's answer (our choice).
        reprompt_after: consecutive rejections of one command after which the experimenter re-prompts
            the participant ("a little closer to the microphone and slower"), who then speaks at the
            re-prompted effort level (our choice: 4, i.e. after both ordinary effort levels failed twice).
        reprompt_s: time the experimenter's re-prompt takes [s] (our choice).
        normal_again_after: consecutive failures of one command after which the experimenter, seeing
            that the re-prompted speech fails too, asks the participant to say it as they did at first
            (the ordinary voice; our choice: twice ``reprompt_after``; docs/shoe.md, sixth session).
    """

    male_fraction: float = 8.0 / 12.0
    stature_male_m: tuple[float, float] = (1.740, 0.070)
    stature_female_m: tuple[float, float] = (1.610, 0.062)
    right_eye_dominant: float = 2.0 / 3.0
    eye_weight_range: tuple[float, float] = (0.0, 1.0)
    reach_fraction_range: tuple[float, float] = (0.9, 0.98)
    pointing_scatter_range_deg: tuple[float, float] = (1.5, 4.0)
    rate_range_wpm: tuple[int, int] = (140, 180)
    snr_range_db: tuple[float, float] = (15.0, 30.0)
    preferred_dxy_range_m: tuple[float, float] = (0.3, 0.5)
    preferred_dz_range_m: tuple[float, float] = (0.3, 0.5)
    comfort_tolerance_m: float = 0.03
    placement_sd_range_m: tuple[float, float] = (0.005, 0.015)
    placement_growth_m: float = 0.2
    foot_speed_m_s: float = 0.1
    reaction_median_range_s: tuple[float, float] = (0.6, 1.2)
    reaction_log_sd: float = 0.25
    stop_timing_sd_s: float = 0.3
    near_miss_rate: float = 0.10
    out_of_grammar_rate: float = 0.05
    repetition_rate: float = 0.05
    reprompt_after: int = 4
    reprompt_s: float = 3.0
    normal_again_after: int = 8


@dataclass(frozen=True)
class Participant:
    """One simulated participant (all angles [rad], lengths [m], times [s]).

    ``bias_rad`` (a constant azimuth turn of the aim) and ``gain`` (unused, 1) are kept for hand-made
    participants (``shoe assist``); the study draws none: the systematic pointing error comes from the
    eye-fingertip mechanism (``stature_m``, ``dominant_eye``, ``eye_weight``, ``reach_fraction``). The
    defaults (a straight arm aimed from the shoulder) make a pointer whose forearm ray hits the target.
    """

    pid: int
    group: int
    order: tuple[str, str]
    voice: str
    rate_wpm: int
    pitch: int
    snr_db: float
    bias_rad: float
    gain: float
    scatter_rad: float
    preferred_dxy_m: float
    preferred_dz_m: float
    placement_sd_m: float
    reaction_median_s: float
    seed: int
    stature_m: float = 1.755
    dominant_eye: str = "right"
    eye_weight: float = 0.0
    reach_fraction: float = 1.0

    @property
    def name(self) -> str:
        return f"P{self.pid:02d}"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Participant:
        return cls(**{**d, "order": tuple(d["order"])})


def make_participants(seed: int, n: int = 12, model: ParticipantModel | None = None) -> list[Participant]:
    """Draw ``n`` participants; the first half is group 1, the second group 2 (§IV-B); within each group
    the first half does speech first, the rest pointing first (counterbalancing by sub-groups)."""
    m = model or ParticipantModel()
    rng = substream(seed, "participants")
    seeds = child_seeds(seed, n)
    voices = [VOICES[i % len(VOICES)] for i in rng.permutation(max(n, len(VOICES)))[:n]]
    out = []
    half = n // 2
    for i in range(n):
        group = 1 if i < half else 2
        j = i if group == 1 else i - half
        size = half if group == 1 else n - half
        order = ("speech", "pointing") if j < (size + 1) // 2 else ("pointing", "speech")
        out.append(Participant(
            pid=i + 1, group=group, order=order, voice=voices[i],
            rate_wpm=int(rng.integers(m.rate_range_wpm[0], m.rate_range_wpm[1] + 1)),
            pitch=int(rng.integers(35, 66)),
            snr_db=float(rng.uniform(*m.snr_range_db)),
            # the former azimuth bias N(0, 8 deg) and gain U(0.85, 1.15) are still drawn and discarded, so the
            # other traits of each participant (rate, SNR, preferences, ...) stay those of earlier runs
            bias_rad=0.0 * float(rng.normal(0.0, 8.0)),
            gain=1.0 + 0.0 * float(rng.uniform(0.85, 1.15)),
            scatter_rad=math.radians(float(rng.uniform(*m.pointing_scatter_range_deg))),
            preferred_dxy_m=float(rng.uniform(*m.preferred_dxy_range_m)),
            preferred_dz_m=float(rng.uniform(*m.preferred_dz_range_m)),
            placement_sd_m=float(rng.uniform(*m.placement_sd_range_m)),
            reaction_median_s=float(rng.uniform(*m.reaction_median_range_s)),
            seed=int(seeds[i]),
            **_anthropometry(substream(int(seeds[i]), "anthropometry"), m),
        ))
    return out


def _intended_tag(text: str) -> str:
    from dressbot.hri.grammar import UTTERANCES

    return UTTERANCES[text]


def _anthropometry(rng: np.random.Generator, m: ParticipantModel) -> dict[str, Any]:
    """Stature, dominant eye and pointing strategy of one participant (own stream: adding these traits
    leaves the other draws of ``make_participants`` unchanged)."""
    male = bool(rng.random() < m.male_fraction)
    mu, sd = m.stature_male_m if male else m.stature_female_m
    return {
        "stature_m": float(np.clip(rng.normal(mu, sd), mu - 3 * sd, mu + 3 * sd)),
        "dominant_eye": "right" if rng.random() < m.right_eye_dominant else "left",
        "eye_weight": float(rng.uniform(*m.eye_weight_range)),
        "reach_fraction": float(rng.uniform(*m.reach_fraction_range)),
    }


#: a prepared rendition of an utterance: (recognised tag or None, audio duration [s])
Rendition = tuple[str | None, float]
#: utterance -> effort level -> renditions
UtteranceBank = dict[str, list[list[Rendition]]]

#: speaking effort after a rejection ("please repeat"): level -> (SNR increase [dB], rate factor); chosen:
#: people repeat louder and slower (Lombard-like), one level per repeat; the last level is the speech
#: after the experimenter's re-prompt (closer to the microphone, slower; our choice)
EFFORT_LEVELS: tuple[tuple[float, float], ...] = ((0.0, 1.0), (6.0, 0.85), (12.0, 0.75))
#: effort levels an ordinary repeat reaches (the last one needs the experimenter's re-prompt)
ORDINARY_LEVELS = 2


def render(p: Participant, text: str, level: int, n: int, rng: np.random.Generator, recognizer: Any,
           rate_jitter: float = 0.1, pitch_jitter: int = 5) -> list[Rendition]:
    """``n`` spoken versions of ``text`` at effort ``level``, each recognised once.

    Each rendition is synthesised in the participant's voice with the rate varied by up to
    ``rate_jitter`` (relative) and the pitch by up to ``pitch_jitter`` (nobody repeats a phrase
    identically), scaled by the effort level (:data:`EFFORT_LEVELS`), mixed with white room noise at the
    participant's SNR (plus the level's increase), and run through the real recogniser.
    """
    from dressbot.hri.audio import add_noise
    from dressbot.hri.tts import synthesize

    snr_up, rate_factor = EFFORT_LEVELS[level]
    out: list[Rendition] = []
    for _ in range(n):
        rate = int(round(p.rate_wpm * rate_factor * (1.0 + rate_jitter * float(rng.uniform(-1, 1)))))
        pitch = int(np.clip(p.pitch + int(rng.integers(-pitch_jitter, pitch_jitter + 1)), 0, 99))
        clean = synthesize(text, voice=p.voice, rate_wpm=rate, pitch=pitch)
        rec = recognizer.recognize(add_noise(clean, p.snr_db + snr_up, rng))
        out.append((rec.tag if rec.accepted else None, clean.duration_s))
    return out


#: re-prompted renditions already made in this process: (participant, text, level, n) -> renditions
_REPROMPTED: dict[tuple[str, str, int, int], tuple[Rendition, ...]] = {}


def reprompt_renditions(p: Participant, text: str, level: int, n: int) -> list[Rendition]:
    """The ``n`` renditions of ``text`` at the re-prompted effort ``level`` (:func:`render` from the
    participant's ``reprompt/<text>`` stream): the same audio and the same recognition every time they are
    needed, so this process synthesises and recognises them once (every trial of the participant that
    reaches the re-prompt replays them)."""
    import json

    key = (json.dumps(p.to_dict(), sort_keys=True), text, level, n)
    if key not in _REPROMPTED:
        from dressbot.hri.speech import shared_recognizer

        _REPROMPTED[key] = tuple(render(p, text, level, n, substream(p.seed, f"reprompt/{text}"),
                                        shared_recognizer()))
    return list(_REPROMPTED[key])


#: further attempts already rendered in this process: (participant, text, level, k) -> rendition
_REPEATED: dict[tuple[str, str, int, int], Rendition] = {}


def repeat_rendition(p: Participant, text: str, level: int, k: int) -> Rendition:
    """The ``k``-th further attempt (k >= 1) at effort ``level`` in one run of failures of ``text``: a new
    rendition (nobody repeats a phrase identically; :func:`render` from the participant's
    ``repeat/<text>/<level>/<k>`` stream), the same every time it is needed, so made once per process.

    The bank holds ``renditions`` versions per level (1 in the quick profile); replaying them made a
    command whose version failed fail again at every repeat, which no person's repeats do."""
    import json

    key = (json.dumps(p.to_dict(), sort_keys=True), text, level, k)
    if key not in _REPEATED:
        from dressbot.hri.speech import shared_recognizer

        _REPEATED[key] = render(p, text, level, 1, substream(p.seed, f"repeat/{text}/{level}/{k}"),
                                shared_recognizer())[0]
    return _REPEATED[key]


def build_bank(p: Participant, utterances: tuple[str, ...], renditions: int, recognizer: Any) -> UtteranceBank:
    """Prepare spoken versions of the utterances and recognise them once (:func:`render`).

    Commands: ``renditions`` at each ordinary effort level (:data:`ORDINARY_LEVELS`); their near-miss
    variants and the out-of-grammar remarks: ``max(1, renditions // 2)`` at the first level (said once,
    never repeated). The re-prompted level is rendered on demand by :class:`SimulatedUser` (rare: only
    a command rejected ``reprompt_after`` times in a row needs it). The study replays these results
    (cached per run, not per trial).
    """
    bank: UtteranceBank = {}
    rng = substream(p.seed, "room_noise")
    for text in utterances:
        bank[text] = [render(p, text, lv, renditions, rng, recognizer) for lv in range(ORDINARY_LEVELS)]
    distractors = [NEAR_MISS_OF[t] for t in utterances if t in NEAR_MISS_OF] + list(OUT_OF_GRAMMAR)
    for text in distractors:
        bank[text] = [render(p, text, 0, max(1, renditions // 2), rng, recognizer)]
    return bank


@dataclass
class UserStats:
    """Counters of one simulated session.

    ``false_accepts``: near-miss or out-of-grammar utterances the recogniser accepted as a command;
    ``wrong_command_accepts``: commands accepted as a different command; ``false_accept_confirmations``:
    of the false accepts, those the assistant answered with a confirmation question instead of acting
    (read from ``session.log.confirmations_asked`` when the session counts confirmations; None when
    it does not).
    """

    utterances: int = 0
    corrections: int = 0
    delivered: int = 0
    dropped: int = 0
    near_misses: int = 0
    out_of_grammar: int = 0
    repetitions: int = 0
    false_accepts: int = 0
    wrong_command_accepts: int = 0
    reprompts: int = 0
    false_accept_confirmations: int | None = None


class SimulatedUser:
    """A participant acting in front of the assistant.

    Args:
        participant: the traits.
        bank: prepared renditions of the utterances.
        config: the assistant's configuration (scene geometry for the body and Kinect 2).
        rng: randomness of this session (reaction times, gestures, rendition choice, foot placement).
        model: participant-model constants.
        tracking: Kinect 2 tracking model.
        tracker_seed: seed of the tracker's noise stream.
    """

    #: end-of-utterance detection latency of the recogniser [s] (chosen)
    ENDPOINT_LATENCY_S = 0.5
    #: time to raise the arm into a pointing gesture [s] (chosen)
    POINT_RAISE_S = 0.8
    #: leg extension / withdrawal movement time [s] (chosen)
    LEG_MOVE_S = 1.5
    #: pushing the foot into the shoe [s] (chosen)
    PUSH_S = 1.5

    def __init__(self, participant: Participant, bank: UtteranceBank, config: AssistConfig,
                 rng: np.random.Generator, model: ParticipantModel | None = None,
                 tracking: TrackingConfig | None = None, tracker_seed: int = 0) -> None:
        from dressbot.humans import SeatedUser, SeatedUserParams
        from dressbot.humans.anthropometry import BodySize

        self.p = participant
        self.bank = bank
        self.config = config
        self.rng = make_rng(rng)
        self.model = model or ParticipantModel()
        sc = config.scene
        sx, sy = sc.user_seat_world_m
        self.body = SeatedUser(SeatedUserParams(size=BodySize.from_stature(participant.stature_m),
                                                p_world_seat=(sx, sy, 0.0), yaw_rad=sc.user_yaw_rad))
        self.q_rest = self.body.rest_q()
        self.leg_amount = 0.0
        self.q = self.body.extend_leg(self.q_rest, "right", 0.0)  # seated with the leg withdrawn
        self.arm_q: F64 | None = None
        self.gesture: Any = None  # tasks.shoe.gesture.Gesture while pointing
        self._T_robot_world = make_transform(np.eye(3), np.array([0.0, 0.0, -sc.robot_base_z_m]))
        pelvis = self.body.joint_positions(self.q_rest)["right_hip"]
        spec = kinect2_config(sc, np.asarray(pelvis)).to_spec()
        T_world_cam = make_transform(np.asarray(spec.R_parent_optical, dtype=float), np.asarray(spec.pos))
        self.tracker = SkeletonTracker(self._T_robot_world @ T_world_cam, tracking, seed=tracker_seed,
                                       p_robot_reference=(0.0, 0.0, 0.0))
        self._sk_cache: tuple[bytes, Any] | None = None
        self.stats = UserStats()
        self._last_text = ""
        self._repeats = 0
        self._reprompted: str | None = None
        #: the command the experimenter asked to be said in the ordinary voice again (normal_again_after)
        self._normal_again: str | None = None
        #: attempts at each effort level in the current run of failures of ``_last_text``
        self._attempts: dict[int, int] = {}
        self.outcomes: list[str] = []  # shoe_fit outcome of every insertion
        #: the MuJoCo shoe model (``tasks.shoe.hanging_shoe``, set by ``study.hang_for_participant``): called
        #: with the toe's placement error (x, y) [m] and the wait before the push [s], returns the outcome;
        #: None: the geometric model of ``tasks.shoe.shoe_fit``
        self.foot_in_world: Callable[[tuple[float, float], float], str] | None = None

    # ------------------------------------------------------------------ body and sensing
    def _skeleton(self) -> Any:
        from dressbot.humans.skeleton import skeleton_from_points

        g = self.gesture
        key = self.q.tobytes() + (np.r_[g.elbow, g.wrist, g.fingertip].tobytes() if g is not None else b"")
        if self._sk_cache is None or self._sk_cache[0] != key:
            pts = self.body.points(self.q)
            if g is not None:  # the pointing arm is where the gesture model put it
                pts = {**pts, "right_elbow": g.elbow, "right_wrist": g.wrist, "right_hand": g.hand,
                       "right_fingertip": g.fingertip, "right_thumb": g.hand}
            self._sk_cache = (key, skeleton_from_points(pts).transformed(self._T_robot_world))
        return self._sk_cache[1]

    def pass_time(self, session: Any, dt_s: float, leg_to: float | None = None) -> None:
        """Let ``dt_s`` pass with 10 Hz skeleton frames; optionally move the leg to ``leg_to`` meanwhile."""
        t_end = session.clock_s + max(0.0, dt_s)
        leg_from = self.leg_amount
        t0 = session.clock_s
        while session.clock_s < t_end - 1e-9:
            step = min(1.0 / self.config.skeleton_rate_hz, t_end - session.clock_s)
            session.advance(step)
            if leg_to is not None:
                frac = min(1.0, (session.clock_s - t0) / max(dt_s, 1e-9))
                self._set_leg(leg_from + (leg_to - leg_from) * frac)
            if self.tracker.due(session.clock_s):
                frame = self.tracker.observe(session.clock_s, {1: self._skeleton()})
                session.on_skeleton(frame)
                if session.clock_s > t_end:  # the robot moved in reaction: the user waited for it
                    break
        if leg_to is not None:
            self._set_leg(leg_to)

    def _set_leg(self, amount: float) -> None:
        self.leg_amount = float(amount)
        q = self.body.extend_leg(self.q_rest, "right", self.leg_amount)
        if self.arm_q is not None:
            q = np.where(np.isnan(self.arm_q), q, self.arm_q)
        self.q = q

    def point_at(self, p_robot: F64) -> None:
        """Point at a robot-frame point as people do (``tasks.shoe.gesture``): the fingertip on the line
        from this participant's aiming origin (between shoulder and dominant eye) to the target, the
        arm at the participant's reach, plus per-gesture motor scatter."""
        from dressbot.tasks.shoe.gesture import ArmGeometry, eye_position, point_gesture

        sc = self.config.scene
        target_w = np.asarray(p_robot, dtype=float) + np.array([0.0, 0.0, sc.robot_base_z_m])
        pts = self.body.points(self.q)
        size = self.body.size
        forward = np.array([math.cos(sc.user_yaw_rad), math.sin(sc.user_yaw_rad), 0.0])
        right = np.asarray(pts["right_shoulder"] - pts["left_shoulder"], dtype=float)
        right[2] = 0.0
        eye = eye_position(pts["head"], forward, right, size.head_radius_m, size.stature_m, self.p.dominant_eye)
        arm = ArmGeometry(size.upper_arm_length_m, size.forearm_length_m, size.hand_length_m,
                          self.p.reach_fraction, self.p.eye_weight)
        d_az = self.p.bias_rad + self.p.scatter_rad * float(self.rng.standard_normal())
        d_el = self.p.scatter_rad * float(self.rng.standard_normal())
        self.gesture = point_gesture(eye, pts["right_shoulder"], target_w, arm, d_az, d_el)

    def lower_arm(self) -> None:
        self.gesture = None
        self.arm_q = None
        self._set_leg(self.leg_amount)

    def reaction_s(self) -> float:
        return float(self.p.reaction_median_s * math.exp(self.model.reaction_log_sd * self.rng.standard_normal()))

    # ------------------------------------------------------------------ speech
    def say(self, session: Any, text: str, react: bool = True) -> Any:
        """Say command ``text`` as this participant does: sometimes first a near-miss variant or an
        out-of-grammar remark (then the command), sometimes the command twice (rates of
        :class:`ParticipantModel`); after ``reprompt_after`` consecutive rejections of the command the
        experimenter re-prompts (louder, slower, closer), and after ``normal_again_after`` asks for the
        ordinary voice again. Returns the session's decision on the (last) command."""
        m = self.model
        u = float(self.rng.random())
        if u < m.near_miss_rate and NEAR_MISS_OF.get(text) in self.bank:
            self.stats.near_misses += 1
            self._utter(session, NEAR_MISS_OF[text], react, intended=None)
            react = True
        elif u < m.near_miss_rate + m.out_of_grammar_rate and OUT_OF_GRAMMAR[0] in self.bank:
            self.stats.out_of_grammar += 1
            remark = OUT_OF_GRAMMAR[int(self.rng.integers(len(OUT_OF_GRAMMAR)))]
            self._utter(session, remark, react, intended=None)
            react = True
        if text == self._last_text and self._repeats >= m.reprompt_after and self._reprompted != text:
            self.stats.reprompts += 1  # the experimenter steps in, as in a real study
            self._reprompted = text
            self.pass_time(session, m.reprompt_s)
            react = True
        elif text == self._last_text and self._repeats >= m.normal_again_after and self._reprompted == text \
                and self._normal_again != text:
            self.stats.reprompts += 1  # the louder speech fails too: "just say it as you did at first"
            self._normal_again = text
            self.pass_time(session, m.reprompt_s)
            react = True
        out = self._utter(session, text, react, intended=text)
        if float(self.rng.random()) < m.repetition_rate:
            self.stats.repetitions += 1
            out = self._utter(session, text, False, intended=text, count_repeat=False)
        return out

    def _utter(self, session: Any, text: str, react: bool, intended: str | None,
               count_repeat: bool = True) -> Any:
        """One utterance: a prepared rendition of ``text`` heard by the session (``intended``: the
        command meant, None for a near-miss or out-of-grammar phrase)."""
        if react:
            self.pass_time(session, self.reaction_s())
        levels = self.bank[text]
        level = 0
        again = intended is not None and text == self._last_text  # a repeat after a failure
        if again and self._normal_again != text:
            reachable = len(EFFORT_LEVELS) if self._reprompted == text else ORDINARY_LEVELS
            level = min(self._repeats, reachable - 1)
        attempt = self._attempts.get(level, 0) if again else 0
        if attempt > 0:  # a further attempt at this level: a new rendition, not a replay
            tag, dur = repeat_rendition(self.p, text, level, attempt)
        else:
            if level >= len(levels):  # the re-prompted effort: rendered now, deterministically per utterance
                levels.append(reprompt_renditions(self.p, text, level, max(1, len(levels[0]))))
            reps = levels[level]
            tag, dur = reps[int(self.rng.integers(len(reps)))]
        self.stats.utterances += 1
        self.pass_time(session, dur + self.ENDPOINT_LATENCY_S)
        cmd = command_for_tag(tag) if tag is not None else None
        rejected_before = session.log.rejected_inputs
        conf_before = getattr(session.log, "confirmations_asked", None)
        out = session.handle_command(cmd, heard=text)
        if intended is None:
            if cmd is not None:
                self.stats.false_accepts += 1
                conf_after = getattr(session.log, "confirmations_asked", None)
                if isinstance(conf_before, int) and isinstance(conf_after, int):
                    self.stats.false_accept_confirmations = (self.stats.false_accept_confirmations or 0) + \
                        int(conf_after > conf_before)
            return out
        misheard = cmd is not None and cmd.tag != _intended_tag(intended)
        if misheard:
            self.stats.wrong_command_accepts += 1
        if not count_repeat:
            return out
        # not understood as meant, rejected or taken for another command (the robot's answer shows it):
        # the next attempt is louder and slower, and repeated failures bring the experimenter's re-prompt
        # (before 2026-12-22 only rejections counted, so a command whose louder rendition was taken for
        # another one, e.g. "that's ok" heard as "stop", went back to the ordinary voice forever)
        if session.log.rejected_inputs > rejected_before or misheard:
            if text != self._last_text:
                self._attempts = {}
            self._attempts[level] = attempt + 1
            self._repeats = self._repeats + 1 if text == self._last_text else 1
        else:
            self._repeats = 0
            self._reprompted = None
            self._normal_again = None
            self._attempts = {}
        self._last_text = text
        return out

    # ------------------------------------------------------------------ task behaviour
    def select(self, session: Any, shoe: str, modality: str) -> None:
        picks = session.log.picks
        if modality == "pointing":
            target = session.available_shoes().get(shoe)
            if target is None:
                target = np.array(self.config.scene.shoe_positions()[shoe])
            self.point_at(target)
            self.pass_time(session, self.POINT_RAISE_S)
            self.say(session, "take this shoe", react=False)
            self.lower_arm()
        else:
            self.say(session, f"take the {shoe} shoe")
        if session.log.picks > picks and session.fsm.holding not in (None, shoe):
            self.stats.corrections += 1

    def insert_foot(self, session: Any) -> bool:
        """Move the foot to the shoe hanging on its ribbon and push it in (``tasks.shoe.shoe_fit``); True
        if the foot's geometry ends inside the shoe.

        The toe's placement error where it crosses the rim grows with the distance between where the
        shoe hangs and where this participant would like it (offset mismatch plus the gripper's real
        distance from the eq. (7) target). The shoe hangs free in yaw on its ribbon (both ends on the rim:
        a bifilar suspension with little restoring torque), so once the toe is through the opening it
        turns with the foot: no yaw error remains (``shoe_fit.insert_foot`` keeps the case of a rigidly
        held shoe).
        """
        from dressbot.tasks.shoe.shoe_fit import hanging_shoe_rim_world

        off = session.delivery_offset
        mismatch = math.hypot(off.d_xy_m - self.p.preferred_dxy_m, off.d_z_m - self.p.preferred_dz_m)
        target = session.delivery_target()
        if target is not None:  # where the gripper really is (a simulated arm may lag or fall short)
            mismatch += float(np.linalg.norm(session.robot.tip_position() - target))
        cap = self.body.foot_capsule("right", self.q)
        toe_r = np.asarray(cap.tip, dtype=float) - np.array([0.0, 0.0, self.config.scene.robot_base_z_m])
        rim_r = hanging_shoe_rim_world(session.robot.tip_position())
        travel = float(np.linalg.norm(rim_r - toe_r))
        wait = self.reaction_s() + travel / self.model.foot_speed_m_s
        self.pass_time(session, wait + self.PUSH_S)
        return self.push_foot_in(mismatch, cap, wait_s=wait)

    def push_foot_in(self, mismatch_m: float, cap: Any = None, wait_s: float = 0.0) -> bool:
        """The push of :meth:`insert_foot`: the toe's placement error grows with ``mismatch_m`` (the
        distance [m] between where the shoe hangs and where this participant would like it); True if the
        foot capsule ``cap`` (default: the right foot now) ends inside the shoe (``tasks.shoe.shoe_fit``, or
        in MuJoCo with :attr:`foot_in_world` after waiting ``wait_s`` [s])."""
        from dressbot.tasks.shoe.shoe_fit import Shoe
        from dressbot.tasks.shoe.shoe_fit import insert_foot as fit

        cap = cap if cap is not None else self.body.foot_capsule("right", self.q)
        sd = self.p.placement_sd_m * (1.0 + mismatch_m / self.model.placement_growth_m)
        err = (float(self.rng.normal(0.0, sd)), float(self.rng.normal(0.0, sd)))
        if self.foot_in_world is not None:
            value = self.foot_in_world(err, wait_s)
        else:
            foot_len = float(np.linalg.norm(np.asarray(cap.tip) - np.asarray(cap.base)))
            value = fit(Shoe.for_foot(foot_len, cap.radius_m), foot_len, cap.radius_m, err, 0.0).value
        self.outcomes.append(value)
        return value == "on"

    def deliver(self, session: Any, shoe: str, modality: str, max_utterances: int = 40) -> bool:
        """One shoe from request to release (§IV-A steps 1-5), reacting to whatever the robot does."""
        inserted: bool | None = None
        start = self.stats.utterances
        while self.stats.utterances - start < max_utterances:
            st = session.state
            fsm = session.fsm
            if st is State.FINISH and fsm.holding is None and shoe not in fsm.available:
                ok = bool(inserted)
                self.stats.delivered += int(ok)
                self.stats.dropped += int(not ok)
                self.pass_time(session, self.reaction_s(), leg_to=0.0)
                return ok
            if st is State.POINTING:
                self.say(session, "stop")
            elif not fsm.started:
                self.say(session, "begin")
            elif st is State.FOLLOW:
                self.say(session, "stop")
            elif st is State.WAIT_FINISH:
                if inserted is None:
                    inserted = self.insert_foot(session)
                self.say(session, "that's ok")
            elif fsm.holding != shoe:
                if shoe not in fsm.available and fsm.holding is None:
                    return False  # the shoe is gone (delivered by mistake)
                self.select(session, shoe, modality)
            elif st in (State.PICK, State.STOP, State.ABORT, State.FINISH):
                if self.leg_amount > 0.5:
                    self.pass_time(session, self.reaction_s(), leg_to=0.0)
                self.say(session, "dress me")
            elif st is State.WAIT_POSTURE:
                if self.leg_amount < 0.5:
                    self.pass_time(session, self.reaction_s())
                    self.pass_time(session, self.LEG_MOVE_S, leg_to=1.0)
                else:
                    self.pass_time(session, 0.5)
            else:
                self.pass_time(session, 0.5)
        return False

    # ------------------------------------------------------------------ personalisation (group 2)
    def calibrate(self, session: Any, max_utterances: int = 30) -> bool:
        """Algorithm 1 with this participant: point at the four shoes in order, confirming each."""
        start = self.stats.utterances
        while self.stats.utterances - start < max_utterances:
            if session.profile.calibrated and session.state is not State.POINTING:
                return True
            if session.state is not State.POINTING:
                self.say(session, "calibrate pointing")
                continue
            shoe = session.fsm.calibration_order[session.fsm.calibration_index]
            self.point_at(np.array(self.config.scene.shoe_positions()[shoe]))
            self.pass_time(session, self.POINT_RAISE_S)
            self.say(session, "that's ok", react=False)
            self.lower_arm()
        return session.profile.calibrated

    def adjust(self, session: Any, max_moves: int = 8) -> None:
        """Algorithm 2 during a delivery (state follow/wait_finish): move until comfortable, then "that's ok"."""
        v = self.config.delivery.adjust_speed_m_s
        for _ in range(max_moves):
            if session.state not in (State.FOLLOW, State.WAIT_FINISH):
                return
            off = session.delivery_offset
            dxy = self.p.preferred_dxy_m - off.d_xy_m
            dz = self.p.preferred_dz_m - off.d_z_m
            if math.hypot(dxy, dz) <= self.model.comfort_tolerance_m:
                break
            if abs(dxy) >= abs(dz):
                direction, remaining = ("back" if dxy > 0 else "forward"), abs(dxy)
            else:
                direction, remaining = ("up" if dz > 0 else "down"), abs(dz)
            self.say(session, f"move {direction}")
            if session.fsm.adjusting != direction:
                self.stop_adjusting(session)  # misheard as another direction, or not heard
                continue
            # say "stop" so that it lands at the preferred offset, with an imperfect anticipation
            stop_dur = float(np.mean([d for _, d in self.bank["stop"][0]]))
            lead = self.p.reaction_median_s + stop_dur + self.ENDPOINT_LATENCY_S
            lead += self.model.stop_timing_sd_s * float(self.rng.standard_normal())
            self.pass_time(session, max(0.0, remaining / v - lead))
            self.stop_adjusting(session, react=False)
        self.stop_adjusting(session)
        for _ in range(4):
            if session.state is not State.FOLLOW:
                break
            self.say(session, "stop")

    def stop_adjusting(self, session: Any, react: bool = True, tries: int = 4) -> None:
        """Say "stop" (again after a rejection) until the adjustment stops."""
        for i in range(tries):
            if session.fsm.adjusting is None:
                return
            self.say(session, "stop", react=react or i > 0)


__all__ = [
    "NEAR_MISS_OF", "OUT_OF_GRAMMAR", "PERSONALIZATION_UTTERANCES", "TASK_UTTERANCES", "VOICES", "Participant",
    "ParticipantModel", "SimulatedUser", "UserStats", "build_bank", "make_participants",
]
