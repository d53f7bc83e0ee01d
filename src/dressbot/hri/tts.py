"""Spoken feedback with espeak-ng (seed 002, §II-C2).

The paper used gTTS (Google's online API); espeak-ng runs offline. The robot speaks from a fixed
vocabulary (:data:`VOCABULARY`, templates with ``{color}``/``{direction}``/``{shoe}`` fields). Every
phrase is also logged and handed to an optional ``echo`` callback (the CLI prints it). In silent mode
nothing is played, but the phrase's duration is still estimated so that simulated clocks include it.
"""

from __future__ import annotations

import logging
import shutil
import subprocess
import threading
from collections.abc import Callable
from dataclasses import dataclass

from dressbot.core.errors import DressbotError, InputError
from dressbot.hri.audio import Audio, wav_bytes_to_audio

log = logging.getLogger(__name__)

#: the robot's phrases (key -> template)
VOCABULARY: dict[str, str] = {
    "ready": "ready to help",
    "taking": "taking the {color} shoe",
    "taking_pointed": "taking the {color} shoe you pointed at",
    "approach": "please, approach",
    "extend_foot": "please, extend your right foot",
    "following": "following your foot",
    "insert": "you can put your foot in the shoe",
    "releasing": "releasing the shoe",
    "going_home": "going to the home position",
    "stopped": "stopped",
    "ok": "OK",
    "moving": "moving {direction}",
    "limit": "I cannot move further {direction}",
    "repeat": "sorry, I did not understand, please repeat",
    "unavailable": "the {color} shoe is not available",
    "not_found": "I cannot see the {color} shoe",
    "no_pointing": "I cannot see where you are pointing, please point again",
    "no_user": "I cannot see you, please stay in front of the camera",
    "no_shoe": "I have no shoe, please select one first",
    "busy": "please wait, I am moving",
    "say_begin": "please, say begin to start",
    "calibration_start": "let us calibrate your pointing",
    "calibration_point": "please, point at the {color} shoe and say that's ok",
    "calibration_done": "calibration finished",
    "calibration_cancelled": "calibration cancelled",
    "adjust_saved": "I will remember this position",
    "finished": "finished, thank you",
    "aborting": "aborting, going home",
    "not_now": "I cannot do that now",
    # read-back before a motion and first contact (issue 15)
    "greeting": "hello, I am the shoe assistant. Say begin to start",
    "not_started": "I am not moving. Say begin to start",
    "confirm_take": "the {color} shoe, shall I take it?",
    "confirm_take_pointed": "the {color} shoe you pointed at, shall I take it?",
    "confirm_dress": "shall I bring the {color} shoe to your foot?",
    "confirm_move": "shall I move {direction}?",
    "confirm_release": "shall I release the {color} shoe?",
    "cancelled": "OK, I will not do it",
    "nothing_to_confirm": "there is nothing to confirm",
    "not_taken": "I did not take the {color} shoe",
}

#: espeak-ng default speaking rate [words per minute]
DEFAULT_RATE_WPM = 160


def phrase(key: str, **fields: str) -> str:
    """The text of vocabulary entry ``key`` with its fields filled in."""
    if key not in VOCABULARY:
        raise InputError(f"phrase: unknown key {key!r}; valid keys: {', '.join(sorted(VOCABULARY))}")
    return VOCABULARY[key].format(**fields)


def espeak_available() -> bool:
    """True if the ``espeak-ng`` program is on PATH."""
    return shutil.which("espeak-ng") is not None


def synthesize(text: str, voice: str = "en-us", rate_wpm: int = DEFAULT_RATE_WPM, pitch: int = 50) -> Audio:
    """Synthesise ``text`` with espeak-ng and return it as 16 kHz mono audio.

    Args:
        text: what to say.
        voice: espeak-ng voice, e.g. ``"en-us"``, ``"en-gb-scotland"``, ``"en-us+f3"``.
        rate_wpm: speaking rate [words per minute] (espeak-ng ``-s``).
        pitch: pitch 0-99 (espeak-ng ``-p``).

    Raises:
        DressbotError: espeak-ng is missing or failed.
    """
    exe = shutil.which("espeak-ng")
    if exe is None:
        raise DressbotError("text-to-speech needs the program 'espeak-ng'", hint="apt-get install espeak-ng")
    try:
        out = subprocess.run(
            [exe, "-v", voice, "-s", str(int(rate_wpm)), "-p", str(int(pitch)), "--stdout", text],
            capture_output=True, check=True, timeout=30,
        ).stdout
    except subprocess.CalledProcessError as exc:
        raise DressbotError(f"espeak-ng failed for voice {voice!r}: {exc.stderr.decode(errors='replace')}") from None
    return wav_bytes_to_audio(out, name=f"espeak-ng({voice})")


def estimate_duration_s(text: str, rate_wpm: int = DEFAULT_RATE_WPM) -> float:
    """Speaking time of ``text`` at ``rate_wpm`` without synthesising it [s] (0.3 s onset + words)."""
    n_words = max(1, len(text.split()))
    return 0.3 + 60.0 * n_words / float(rate_wpm)


@dataclass(frozen=True)
class Utterance:
    """One phrase the robot said.

    Attributes:
        key: vocabulary key.
        text: the words.
        duration_s: speaking time [s].
    """

    key: str
    text: str
    duration_s: float


class Speaker:
    """The robot's voice.

    Args:
        voice: espeak-ng voice.
        rate_wpm: speaking rate [words per minute].
        silent: do not play audio (batch runs); durations are estimated.
        echo: called with each phrase's text (e.g. ``print``).
    """

    def __init__(
        self,
        voice: str = "en-us",
        rate_wpm: int = DEFAULT_RATE_WPM,
        silent: bool = False,
        echo: Callable[[str], None] | None = None,
    ) -> None:
        self.voice = voice
        self.rate_wpm = rate_wpm
        self.silent = silent or not espeak_available()
        self.echo = echo
        self.history: list[Utterance] = []
        self._lock = threading.Lock()

    def say(self, key: str, **fields: str) -> Utterance:
        """Speak vocabulary entry ``key``; returns what was said and how long it takes [s]."""
        text = phrase(key, **fields)
        dur = estimate_duration_s(text, self.rate_wpm)
        utt = Utterance(key, text, dur)
        with self._lock:
            self.history.append(utt)
        log.debug("robot says: %s", text)
        if self.echo is not None:
            self.echo(text)
        if not self.silent:
            exe = shutil.which("espeak-ng")
            if exe is not None:
                try:
                    subprocess.run([exe, "-v", self.voice, "-s", str(self.rate_wpm), text],
                                   capture_output=True, check=False, timeout=30)
                except (OSError, subprocess.TimeoutExpired) as exc:
                    log.warning("espeak-ng could not play %r: %s", text, exc)
        return utt
