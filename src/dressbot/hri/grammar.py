"""The spoken commands of seed 002, Table II, as a grammar with semantic tags.

Table II of the paper (utterance -> semantic tag -> robot action)::

    "begin"                   start       waits for the user to select a shoe
    "calibrate pointing"      pointing    starts the pointing calibration
    "take this shoe"          take        picks up the shoe pointed at
    "take the {color} shoe"   {color}     picks up the {color} shoe
    "dress me"                dress       waits for the dressing posture
    "move {direction}"        {direction} moves the end effector in {direction}
    "stop"                    stop        stops moving
    "that's ok"               ok          releases the shoe from the gripper
    "abort"                   abort       returns to the home position

Beyond Table II, the answers to the assistant's read-back before a motion (issue 15: "the red shoe,
shall I take it?"): ``"yes"`` (tag ``yes``; ``"that's ok"`` also confirms) and ``"no"`` (tag ``no``).

The same tags come from the speech recogniser (:mod:`dressbot.hri.speech`, which decodes with the JSGF
text of :func:`jsgf_grammar`) and from typed text (:func:`parse_text`), so the decision module never
knows which modality produced a command.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

#: shoe colours of the paper (§II-C6), in the order of the calibration routine (Algorithm 1, line 3)
COLORS: tuple[str, ...] = ("blue", "red", "green", "yellow")
#: adjustment directions of §III-B
DIRECTIONS: tuple[str, ...] = ("forward", "back", "up", "down")
#: every semantic tag the grammar can produce
TAGS: tuple[str, ...] = ("start", "pointing", "take", *COLORS, "dress", *DIRECTIONS, "stop", "ok", "abort",
                         "yes", "no")
#: answers to a read-back: affirmative and negative tags
AFFIRMATIVE_TAGS: tuple[str, ...] = ("yes", "ok")
NEGATIVE_TAGS: tuple[str, ...] = ("no",)


@dataclass(frozen=True)
class Command:
    """A recognised command.

    Attributes:
        tag: semantic tag of Table II (one of :data:`TAGS`).
        text: the canonical utterance, e.g. ``"take the blue shoe"``.
    """

    tag: str
    text: str

    @property
    def color(self) -> str | None:
        """The requested shoe colour for a colour tag, else None."""
        return self.tag if self.tag in COLORS else None

    @property
    def direction(self) -> str | None:
        """The adjustment direction for a direction tag, else None."""
        return self.tag if self.tag in DIRECTIONS else None


def _table() -> dict[str, str]:
    table = {
        "begin": "start",
        "calibrate pointing": "pointing",
        "take this shoe": "take",
        "dress me": "dress",
        "stop": "stop",
        "that's ok": "ok",
        "abort": "abort",
        "yes": "yes",
        "no": "no",
    }
    for c in COLORS:
        table[f"take the {c} shoe"] = c
    for d in DIRECTIONS:
        table[f"move {d}"] = d
    return table


#: canonical utterance -> semantic tag (the 15 sentences of Table II with {color}/{direction} expanded, and
#: the two read-back answers "yes"/"no")
UTTERANCES: dict[str, str] = _table()
#: semantic tag -> canonical utterance
TAG_TO_TEXT: dict[str, str] = {tag: text for text, tag in UTTERANCES.items()}
#: words of the grammar (for the recogniser's pronunciation dictionary)
WORDS: tuple[str, ...] = tuple(sorted({w for u in UTTERANCES for w in u.split()}))


def jsgf_grammar(name: str = "dressing") -> str:
    """JSGF text of Table II with one rule per semantic tag.

    The semantic tag of a decoded sentence is looked up in :data:`UTTERANCES` (pocketsphinx does not
    return JSGF ``{tags}``), so the grammar and the table cannot disagree.
    """
    colors = " | ".join(COLORS)
    directions = " | ".join(DIRECTIONS)
    return (
        "#JSGF V1.0;\n"
        f"grammar {name};\n"
        "public <command> = <start> | <pointing> | <take> | <color> | <dress> | <direction>"
        " | <stop> | <ok> | <abort> | <yes> | <no>;\n"
        "<start> = begin;\n"
        "<pointing> = calibrate pointing;\n"
        "<take> = take this shoe;\n"
        f"<color> = take the ({colors}) shoe;\n"
        "<dress> = dress me;\n"
        f"<direction> = move ({directions});\n"
        "<stop> = stop;\n"
        "<ok> = that's ok;\n"
        "<abort> = abort;\n"
        "<yes> = yes;\n"
        "<no> = no;\n"
    )


#: near-miss garbage model: sentences that share most words with a command but are not commands. Its
#: best path competes with the command grammar's best path (``dressbot.hri.speech``); a command is accepted
#: only if the command grammar explains the audio better than this grammar by a margin. Colours and
#: directions outside Table II, other objects, other verbs with the same frame, and single command words.
NEAR_MISS_COLORS: tuple[str, ...] = ("purple", "black", "white", "pink", "orange", "brown", "gray")
def _near_miss_sentences() -> tuple[str, ...]:
    out = [f"take the {c} shoe" for c in NEAR_MISS_COLORS]
    out += [f"take {d} {o}" for d in ("the", "this", "that") for o in ("sock", "boot")]
    out += ["take it", "take that", "take the shoe", "take this"]
    out += [f"move {d}" for d in ("it", "left", "right", "away", "closer")] + ["move"]
    out += [f"{v} {d} shoe" for v in ("pick", "give", "bring") for d in ("the", "this")]
    out += ["address me", "press me", "stop it", "that's all", "start"]
    out += ["shoe", "take", "the", "dress", "pointing", "hello"]
    assert not set(out) & set(UTTERANCES)
    return tuple(out)


#: the near-miss sentences (none is a command)
NEAR_MISS_SENTENCES: tuple[str, ...] = _near_miss_sentences()
NEAR_MISS_JSGF = (
    "#JSGF V1.0;\n"
    "grammar nearmiss;\n"
    "public <near> = " + " | ".join(NEAR_MISS_SENTENCES) + ";\n"
)

#: words of the near-miss grammar (added to the recogniser's dictionary)
NEAR_MISS_WORDS: tuple[str, ...] = ("purple", "black", "white", "pink", "orange", "brown", "gray", "sock",
                                    "boot", "it", "that", "left", "right", "away", "closer", "pick", "give",
                                    "bring", "address", "press", "all", "start", "hello")


_ALIASES = {
    "okay": "ok",
    "thats": "that's",
    "that is": "that's",
    "backward": "back",
    "backwards": "back",
}


def normalise_text(text: str) -> str:
    """Lower-case, drop punctuation (keeping apostrophes), collapse spaces, apply a few spelling aliases."""
    s = text.lower().replace("\u2019", "'")
    s = re.sub(r"[^a-z' ]+", " ", s)
    s = " ".join(s.split())
    for a, b in _ALIASES.items():
        s = re.sub(rf"\b{re.escape(a)}\b", b, s)
    return " ".join(s.split())


def parse_text(text: str) -> Command | None:
    """Typed-text input: the command whose utterance ``text`` is (after :func:`normalise_text`), else None.

    Only the sentences of the grammar are accepted, exactly as by voice: ``"Take the blue shoe!"`` and
    ``"that's okay"`` are commands, ``"take the purple shoe"`` is not. A bare tag (``"blue"``,
    ``"forward"``, ``"ok"``) is also accepted as a typing shortcut.
    """
    s = normalise_text(text)
    if s in UTTERANCES:
        return Command(UTTERANCES[s], s)
    if s in TAG_TO_TEXT:
        return Command(s, TAG_TO_TEXT[s])
    return None


def command_for_tag(tag: str) -> Command:
    """The :class:`Command` of a semantic tag (raises ``KeyError`` for an unknown tag)."""
    return Command(tag, TAG_TO_TEXT[tag])
