"""False commands per minute on everyday motion, and scripted mime recognition, in one run.

The decision maker is trained on the synthetic robot behaviours only (100 per class, default
:class:`recogniser.pipeline.RecogniserConfig`) and fed whole recordings frame by frame:

* **False command rate**: MSRC-12 and UTKinect. Nobody there mimes a quadrotor, so every
  emitted behaviour is a false command. Each dataset is split by person into the part the
  stream's gates were tuned on (MSRC-12 subjects p01-p15, UTKinect s01-s05) and the
  held-out part (MSRC-12 p16-p30, UTKinect s06-s10); both are reported, and all data.
  Minutes are tracked minutes (frame gaps longer than ``max_gap`` are not counted).
* **Scripted recognition**: :func:`tracker.scripted_mime.scripted_session` seeds 0-19 (five
  mimes each). A mime is recognised when its behaviour is emitted after its stroke starts
  and within 2 s of its end; any other emitted behaviour is wrong.

Run: ``python -m bench.false_command_bench [--quick]`` (``--quick``: every fourth recording
and seeds 0-9, under a minute).
"""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import numpy as np

from contract.fitted import shipped_rejection
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig, fit_library
from recogniser.streaming import run_stream
from recogniser.synthetic_flights import synthetic_behaviours
from recogniser.types import NO_GESTURE
from tracker.scripted_mime import scripted_session

COMMAND = "python -m bench.false_command_bench"
DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data"
_MSRC_SUBJECT = re.compile(r"_p(\d+)\.csv")
_UTK_SUBJECT = re.compile(r"joints_s(\d+)_")


def _row(quantity: str, value, unit: str, command: str) -> dict:
    if isinstance(value, float):
        value = round(value, 3)
    return {"quantity": quantity, "value": value, "unit": unit, "command": command}


def _tracked_minutes(times: np.ndarray, max_gap: float) -> float:
    steps = np.diff(times)
    return float(steps[steps <= max_gap].sum() / 60.0)


def _split(dataset: str, file: Path) -> str:
    if dataset == "MSRC-12":
        match = _MSRC_SUBJECT.search(file.name)
        return "tuning" if match and int(match.group(1)) <= 15 else "held-out"
    match = _UTK_SUBJECT.search(file.name)
    return "tuning" if match and int(match.group(1)) <= 5 else "held-out"


def false_commands(
    model: BehaviourModel, config: RecogniserConfig, quick: bool, command: str
) -> list[dict]:
    from tracker.importers import load_msrc12, load_utkinect

    sources = {
        "MSRC-12": (sorted((DATA / "MSRC12" / "data").glob("*.csv.xz")), load_msrc12),
        "UTKinect": (
            sorted((DATA / "UTKinect_Action3D" / "joints").glob("joints_s*_e*.txt")),
            load_utkinect,
        ),
    }
    rows = []
    for dataset, (files, load) in sources.items():
        if not files:
            continue
        if quick:
            files = files[::4]
        minutes: Counter[str] = Counter()
        commands: dict[str, Counter[str]] = {"tuning": Counter(), "held-out": Counter()}
        recordings: Counter[str] = Counter()
        for file in files:
            track = load(file)
            decisions, _ = run_stream(track, model, config)
            split = _split(dataset, file)
            minutes[split] += _tracked_minutes(track.times, config.max_gap)
            recordings[split] += 1
            commands[split].update(
                d.behaviour for d in decisions if d.changed and d.behaviour != NO_GESTURE
            )
        commands["all"] = commands["tuning"] + commands["held-out"]
        minutes["all"] = minutes["tuning"] + minutes["held-out"]
        recordings["all"] = recordings["tuning"] + recordings["held-out"]
        for split in ("tuning", "held-out", "all"):
            count = commands[split]
            which = ", ".join(f"{b} {n}" for b, n in sorted(count.items())) or "none"
            total = sum(count.values())
            name = f"{dataset} {split} ({recordings[split]} recordings, {minutes[split]:.1f} min)"
            rows.append(
                _row(
                    f"false command rate, {name}; {total} commands: {which}",
                    total / minutes[split] if minutes[split] > 0 else 0.0,
                    "commands/min",
                    command,
                )
            )
    return rows


def scripted(
    model: BehaviourModel, config: RecogniserConfig, seeds: range, command: str
) -> list[dict]:
    recognised = total = wrong = 0
    lateness: list[float] = []
    for seed in seeds:
        track, segments = scripted_session(random_state=seed)
        decisions, _ = run_stream(track, model, config)
        matched: set[int] = set()
        total += len(segments)
        for d in decisions:
            if not d.changed or d.behaviour == NO_GESTURE:
                continue
            hit = next(
                (
                    i
                    for i, s in enumerate(segments)
                    if i not in matched
                    and s.behaviour == d.behaviour
                    and s.start < d.time
                    and d.time < s.end + 2.0
                ),
                None,
            )
            if hit is None:
                wrong += 1
            else:
                matched.add(hit)
                lateness.append(d.time - segments[hit].end)
        recognised += len(matched)
    span = f"seeds {seeds.start}-{seeds.stop - 1}"
    return [
        _row(f"scripted mimes recognised ({span})", f"{recognised}/{total}", "mimes", command),
        _row(f"scripted wrong behaviours emitted ({span})", wrong, "commands", command),
        _row(
            f"scripted latest recognition after stroke end ({span})",
            float(max(lateness)) if lateness else float("nan"),
            "s",
            command,
        ),
    ]


def measure(quick: bool = False) -> list[dict]:
    """Every number of this benchmark as rows (quantity, value, unit, command)."""
    command = f"{COMMAND} --quick" if quick else COMMAND
    pipeline, config = fit_library(synthetic_behaviours(100, random_state=0))
    model = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    rows = scripted(model, config, range(10) if quick else range(20), command)
    if (DATA / "MSRC12").is_dir() or (DATA / "UTKinect_Action3D").is_dir():
        rows += false_commands(model, config, quick, command)
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
