"""``pantomime demo`` (``make demo``): the embedded default, no camera needed.

A scripted person mimes take-off, hover, circle, summon and land; the recogniser, trained
on the synthetic behaviour library only (no human examples), follows the joint stream frame
by frame and prints each decision as it happens. The exit code is 0 only if every mime was
recognised, in order, with no other behaviour emitted.

(The full demo, with the simulator, Zenoh and the service flying the drone, replaces this
once those parts exist; the recogniser part stays the same.)
"""

from __future__ import annotations

import argparse

from recogniser.behaviours import BEHAVIOURS, NO_GESTURE
from recogniser.streaming import DecisionMaker
from tracker.scripted_mime import scripted_session

from .library import SYNTHETIC, train


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=1, help="seed of the scripted person")
    parser.add_argument("--library", default=SYNTHETIC)
    parser.add_argument(
        "--mimes", default="take_off,hover,circle,summon,land", help="comma-separated mimes"
    )


def run(args: argparse.Namespace) -> int:
    mimes = tuple(m.strip() for m in args.mimes.split(",") if m.strip())
    unknown = [m for m in mimes if m not in BEHAVIOURS]
    if unknown:
        print(f"pantomime demo: unknown mime(s) {unknown}; choose from {', '.join(BEHAVIOURS)}")
        return 2
    model, config = train(args.library)
    track, segments = scripted_session(mimes, random_state=args.seed)
    print(
        f"library: {args.library} ({', '.join(model.classes)}); person: scripted seed {args.seed}"
    )
    rate = track.frame_rate
    print(f"streaming {track.n_frames} frames ({track.duration:.1f} s) at ~{rate:.0f} Hz\n")
    stream = DecisionMaker(model, config, track.joint_names)
    emitted: list[tuple[float, str, float]] = []
    for number, segment in enumerate(segments, 1):
        span = f"from {segment.start:.1f} s to {segment.end:.1f} s"
        print(f"   [mime {number}: {segment.behaviour} {span}]")
    print()
    for time, frame in zip(track.times, track.positions, strict=True):
        decision = stream.push(float(time), frame)
        if decision is None or not decision.changed:
            continue
        print(f"{decision.time:7.2f} s  -> {decision.behaviour:<10} p={decision.confidence:.2f}")
        if decision.behaviour != NO_GESTURE:
            emitted.append((decision.time, decision.behaviour, decision.confidence))
    print("\nsummary")
    ok = len(emitted) == len(segments)
    for index, segment in enumerate(segments):
        got = emitted[index] if index < len(emitted) else None
        if got is None:
            print(f"  {segment.behaviour:<10} -> (nothing)")
            ok = False
            continue
        hit = got[1] == segment.behaviour
        ok &= hit
        print(
            f"  {segment.behaviour:<10} -> {got[1]:<10} p={got[2]:.2f}  "
            f"{got[0] - segment.end:+.2f} s after the stroke ended  {'ok' if hit else 'WRONG'}"
        )
    extra = emitted[len(segments) :]
    for time, behaviour, _ in extra:
        print(f"  unexpected {behaviour} at {time:.2f} s")
    print("demo passed" if ok else "demo FAILED")
    return 0 if ok else 1
