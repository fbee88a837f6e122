"""Issues 10 and 16: real and generated people through the deployed service, and the
operating curve of the learnt rejection.

* **Per dataset and part**, through the service's hub and safety gate with their default
  settings (:mod:`evaluation.service_path`: frames encoded as a tracker sends them, gesture
  control on, the person in control, the stand-in drone always ready): mimes commanded,
  wrong behaviours, median stroke end to command, false motion commands and false hovers an
  hour of non-mime motion, and the failsafe's hovers. Sources and parts as
  ``python -m evaluation.mimes`` (:mod:`evaluation.splits`), with the independent people
  generator (:mod:`evaluation.independent`, test only) beside ours.
* **The operating curves**: mimes commanded against false commands an hour as the rejection
  threshold sweeps (the shipped trees, ``recogniser/data/rejection.json``), on the tuning
  part and, for information only, the test part; ``bench/operating_curve.png``, the shipped
  threshold marked. The threshold was chosen on the cross-validated tuning curve of
  ``python -m evaluation.fit_rejection``, whose mimes are flight-mimes; on this bench's
  tuning curve the real tuning subjects are in the trees' fit data. The curves' generated
  mimes are our people generator's (tuning) and ours and the independent generator's (test);
  neither was fitted on.

Windows are recorded once per recording and replayed through the real stream, hub and gate
for every threshold (:mod:`evaluation.windows`); the bench checks on one recording of every
source that the replay gives the live service's commands.

Run: ``python -m bench.people_bench [--quick]`` (``--quick``: 10 generator seeds a part and
every fourth MSRC-12 file).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from contract.fitted import shipped_rejection
from evaluation import mimes, operating_curve
from evaluation.scoring import Summary, score_recording
from evaluation.service_path import run_service
from evaluation.windows import Recording, record, replay

COMMAND = "python -m bench.people_bench"
PNG = Path(__file__).resolve().parent / "operating_curve.png"
MIME_SOURCES = (
    "people mimes",
    "MSR Action3D a09 circles",
    "Labanotation Ges04 comehere",
    "scripted (tuned on)",
)
REAL_EVERYDAY = ("MSR Action3D other actions", "MSRC-12", "UTKinect", "Labanotation other takes")


def _row(quantity: str, value, unit: str, command: str) -> dict:
    if isinstance(value, float):
        value = "-" if math.isnan(value) else round(value, 2)
    return {"quantity": quantity, "value": value, "unit": unit, "command": command}


def _rates(summary: Summary) -> str:
    return (
        f"{summary.false_motion_per_hour:.1f} ({summary.false_motion}; <= "
        f"{summary.rate_upper(summary.false_motion):.1f}) / "
        f"{summary.false_hover_per_hour:.1f} ({summary.false_hover}; <= "
        f"{summary.rate_upper(summary.false_hover):.1f})"
    )


def source_rows(
    source: mimes.Source,
    recordings: Sequence[Recording],
    summary: Summary,
    failsafes: int,
    command: str,
) -> list[dict]:
    name = f"{source.name}, {source.part} ({source.data})"
    rows = []
    if summary.mimes:
        low, high = summary.recall_interval()
        rows += [
            _row(
                f"{name}: mimes commanded (95 % CI {100 * low:.0f}-{100 * high:.0f} %)",
                f"{summary.hits}/{summary.mimes} ({100 * summary.recall:.1f} %)",
                "mimes",
                command,
            ),
            _row(f"{name}: wrong behaviour commanded", summary.wrong, "mimes", command),
            _row(f"{name}: median stroke end to command", summary.median_latency, "s", command),
            _row(
                f"{name}: extra commands around mimes (motion/hover)",
                f"{summary.extra_motion}/{summary.extra_hover}",
                "commands",
                command,
            ),
        ]
    if summary.exposure > 0:
        rows.append(
            _row(
                f"{name}: false motion / false hover ({summary.exposure / 60:.1f} min)",
                _rates(summary),
                "per hour (count; 95 % upper)",
                command,
            )
        )
    rows.append(
        _row(f"{name}: failsafe hovers (lost tracking, stalls)", failsafes, "hovers", command)
    )
    return rows


def measure(quick: bool = False) -> list[dict]:
    """Every number of this benchmark as rows (quantity, value, unit, command)."""
    from service.library import train

    command = f"{COMMAND} --quick" if quick else COMMAND
    data = mimes.shared_data()
    if not data.is_dir():
        return [_row("shared data", "absent", "", command)]
    model, config = train()
    rejection = shipped_rejection()
    rows: list[dict] = [
        _row(
            "rejection threshold shipped (chosen on the cross-validated tuning curve)",
            rejection.threshold,
            "",
            "python -m evaluation.fit_rejection",
        ),
    ]
    curve_groups: dict[str, dict[str, list[Recording]]] = {"tuning": {}, "test": {}}
    checked = 0
    for source in mimes.sources(data, quick):
        recordings = [record(case, model, config) for case in source.cases()]
        scores, failsafes = [], 0
        for k, recording in enumerate(recordings):
            run = replay(recording, model, config, rejection)
            if k == 0:  # the replay must be the live service
                live = run_service(recording.case.track, model, config)
                if live.emissions != run.emissions:
                    raise AssertionError(f"{source.name}: replay differs from the live service")
                checked += 1
            failsafes += len(run.failsafes)
            case = recording.case
            scores.append(
                score_recording(run.emissions, case.mimes, case.non_mimes, exposure=case.exposure)
            )
        rows += source_rows(source, recordings, Summary.of(scores), failsafes, command)
        group = _curve_group(source.name)
        if group is not None and source.part in curve_groups:
            curve_groups[source.part].setdefault(group, []).extend(recordings)
    rows.append(
        _row(
            "sources whose first recording replayed exactly as the live service",
            checked,
            "sources",
            command,
        )
    )
    curves = {
        part: operating_curve.sweep(groups, model, config, rejection)
        for part, groups in curve_groups.items()
    }
    for part, points in curves.items():
        for point in points:
            rows.append(_curve_row(part, point, rejection.threshold, command))
    plot(curves, rejection.threshold)
    rows.append(_row("operating curve figure", f"bench/{PNG.name}", "", command))
    return rows


def _curve_group(name: str) -> str | None:
    if name == "people mimes" or name == f"{mimes.INDEPENDENT} mimes":
        return "mimes"
    if name in ("people everyday", f"{mimes.INDEPENDENT} everyday"):
        return "everyday"
    if name in ("MSR Action3D a09 circles", "Labanotation Ges04 comehere"):
        return "real mimes"
    if name in REAL_EVERYDAY:
        return "real everyday"
    return None


def _curve_row(part: str, point: operating_curve.Point, chosen: float, command: str) -> dict:
    generated, real = point.summary("mimes"), point.summary("real mimes")
    everyday = point.summary("real everyday")
    mark = " (shipped)" if math.isclose(point.threshold, chosen) else ""
    value = (
        f"generated {generated.hits}/{generated.mimes}, real {real.hits}/{real.mimes}; "
        f"real everyday {_rates(everyday)}"
    )
    return _row(
        f"operating curve, {part}, threshold {point.threshold:g}{mark}",
        value,
        "mimes commanded; false motion / hover per hour",
        command,
    )


def plot(curves: dict[str, list[operating_curve.Point]], chosen: float) -> None:
    """Mimes commanded against false commands an hour of real everyday motion, per part."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for axis, motion in zip(axes, (True, False), strict=True):
        for part, points in curves.items():
            style = "-o" if part == "tuning" else "--s"
            rates = [
                p.summary("real everyday").false_motion_per_hour
                if motion
                else p.summary("real everyday").false_hover_per_hour
                for p in points
            ]
            recall = [100 * p.recall for p in points]
            axis.plot(rates, recall, style, label=f"{part}", alpha=0.85)
            for p, x, y in zip(points, rates, recall, strict=True):
                if math.isclose(p.threshold, chosen):
                    axis.plot(
                        x,
                        y,
                        "*",
                        markersize=18,
                        color="crimson",
                        label=f"shipped threshold {chosen:g} ({part})",
                    )
                elif p.threshold in (0.1, 0.5, 0.9, 0.99):
                    axis.annotate(
                        f"{p.threshold:g}",
                        (x, y),
                        textcoords="offset points",
                        xytext=(4, -10),
                        fontsize=8,
                    )
        limit = 1.0 if motion else 6.0
        axis.axvline(limit, color="grey", linestyle=":", label=f"target <= {limit:g}/h")
        axis.axhline(90, color="grey", linestyle="-.", label="target >= 90 %")
        axis.set_xscale("symlog", linthresh=1.0)
        axis.set_xlim(left=0)  # rates are never negative: no empty half-axis
        axis.set_xlabel(f"false {'motion commands' if motion else 'hovers'} per hour")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8, loc="lower right")
    axes[0].set_ylabel("mimes commanded through the service (%)")
    figure.suptitle(
        "Operating curve of the learnt rejection: mimes of generated and real people against\n"
        "false commands in real everyday motion (MSRC-12, UTKinect, MSR Action3D; "
        "python -m bench.people_bench)"
    )
    figure.tight_layout()
    figure.savefig(PNG, dpi=110)
    plt.close(figure)


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
