"""``dressbot hri``: recognise a spoken command from a WAV file, or synthesise a phrase.

Examples::

    dressbot hri recognize command.wav --json
    #   {"text": "take the blue shoe", "tag": "blue", "accepted": true, "confidence": 0.87, …}
    dressbot hri say "take the blue shoe" --out command.wav   # espeak-ng to a WAV file
    dressbot hri grammar                           # print the JSGF grammar of Table II
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from dressbot.core.errors import InputError


def _recognize(args: argparse.Namespace) -> int:
    from dressbot.hri.speech import RecognizerConfig, SpeechRecognizer

    cfg = RecognizerConfig() if args.gap_offset is None else RecognizerConfig(gap_offset=args.gap_offset)
    rec = SpeechRecognizer(cfg).recognize_file(args.file)
    if args.json:
        print(json.dumps(rec.to_json()))
    else:
        verdict = (f"accepted as '{rec.tag}'" if rec.accepted else f"rejected ({rec.reason})") + \
            f", confidence {rec.confidence:.2f}"
        print(f"{args.file}: \"{rec.text}\" {verdict}")
    return 0 if rec.accepted or not args.strict else 3


def _say(args: argparse.Namespace) -> int:
    from dressbot.hri.audio import write_wav
    from dressbot.hri.tts import synthesize

    text = " ".join(args.text).strip()
    if not text:
        raise InputError("text: nothing to say")
    audio = synthesize(text, voice=args.voice, rate_wpm=args.rate)
    if args.out:
        write_wav(args.out, audio)
        print(f"wrote {args.out} ({audio.duration_s:.2f} s, 16 kHz mono)")
    else:
        import shutil
        import subprocess

        exe = shutil.which("espeak-ng")
        if exe:
            subprocess.run([exe, "-v", args.voice, "-s", str(args.rate), text], check=False, capture_output=True)
        print(text)
    return 0


def _grammar(args: argparse.Namespace) -> int:
    from dressbot.hri.grammar import UTTERANCES, jsgf_grammar

    if args.json:
        print(json.dumps(UTTERANCES, indent=2))
    else:
        print(jsgf_grammar(), end="")
    return 0


def _roc(args: argparse.Namespace) -> int:
    from dressbot.hri.rejection_roc import run

    res = run(Path(args.out), workers=args.workers, records=Path(args.records) if args.records else None)
    keys = ("word_max_gap", "gap_offset", "min_nbest_margin", "template_veto_margin", "template_min_margin",
            "template_max_excess", "template_switch_margin", "motion_tie_margin", "skip_confirmation_min_confidence")
    print(json.dumps({k: res[k] for k in keys} | {split: res[split]["all"] for split in ("tuning", "heldout")},
                     indent=1))
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``hri`` sub-commands."""
    sub = parser.add_subparsers(dest="hri_command")
    p = sub.add_parser("recognize", help="recognise a Table II command in a WAV file (any rate/channels)")
    p.add_argument("file", help="WAV file")
    p.add_argument("--json", action="store_true", help='print {"text", "tag", "accepted", ...} as JSON')
    p.add_argument("--gap-offset", type=float, default=None,
                   help="added to every word's rejection threshold [nats/frame] instead of the fitted "
                        "offset; larger is more lenient")
    p.add_argument("--strict", action="store_true", help="exit code 3 when the utterance is rejected")
    p.set_defaults(func=_recognize)
    p = sub.add_parser("say", help="speak a phrase with espeak-ng, or write it to a WAV file")
    p.add_argument("text", nargs="+")
    p.add_argument("--voice", default="en-us", help="espeak-ng voice (default en-us)")
    p.add_argument("--rate", type=int, default=160, help="speaking rate [words/min]")
    p.add_argument("--out", help="write a 16 kHz mono WAV file instead of playing")
    p.set_defaults(func=_say)
    p = sub.add_parser("grammar", help="print the JSGF grammar (or the utterance -> tag table with --json)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_grammar)
    p = sub.add_parser("roc", help="fit rejection thresholds on the tuning voices, report tuning and held-out (~5 min)")
    p.add_argument("--out", default="out/shoe/rejection_roc.json")
    p.add_argument("--records", help="reuse the utterance records of an earlier run (OUT with .records.json)")
    p.add_argument("--workers", type=int, default=2)
    p.set_defaults(func=_roc)
