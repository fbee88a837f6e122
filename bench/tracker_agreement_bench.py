"""Where the thesis and flat backends put the hands, against BlazePose, on every shared clip.

Every clip under ``shared/data/video`` (the 20 ``intel_asl_gestures`` webcam clips, the
JHMDB goalkeeper, the four ``slp_pose_signing`` clips, the squats) goes through BlazePose
(the reference: it sat on the body in every frame looked at, issue 17) and through the
``thesis`` and ``flat`` backends (:func:`tracker.camera.evaluation.hand_agreement`):

* **hand-frames**: one hand in one frame that the backend says and BlazePose sees with both
  shoulders; **within** half a shoulder width of BlazePose's hand, **beyond** one (on the
  wrong thing); **coverage**: the share of BlazePose's hand-frames the backend says at all
  (saying "hand lost" is allowed, and shows here); **unconfirmed**: hands said where
  BlazePose sees none;
* **tracked**: the share of frames the backend calls tracked, and of those the share with
  its head within one shoulder width of BlazePose's (:func:`person_agreement`).

JHMDB's face (~15 px) is under the front end's default smallest face (36 px): the clip is
also run with ``--min-face 12``.

Contact sheets (``out/tracker_bench/contact_*.png``, not committed): per clip a row of four
frames through the thesis backend (its overlay, BlazePose's hands as yellow (left) and
green (right) crosses) and, last, BlazePose's own overlay of the middle frame.

Run: ``python -m bench.tracker_agreement_bench [--quick] [--against REV]`` (``--quick``:
six clips; ``--against REV``: the same measure on the tracker of another commit, e.g. the
one before issue 17's gating, ``4decfd0``, its ``tracker``, ``recogniser`` and ``contract``
taken from git and this tree's measuring functions put in).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .tracker_bench import OUT, VIDEO, _pin_one_core, _row, _track

COMMAND = "python -m bench.tracker_agreement_bench"
QUICK = ("again", "please", "Goal_Keeping_Tips_catch_f_cm_np1_fr_med_2", "SOUP", "test_video")


def clips() -> list[Path]:
    """Every shared clip, in a fixed order."""
    return [
        *sorted((VIDEO / "intel_asl_gestures").glob("*.mkv")),
        *sorted((VIDEO / "jhmdb_goalkeeper_catch").glob("*.avi")),
        *sorted((VIDEO / "slp_pose_signing").glob("*.mp4")),
        *sorted((VIDEO / "tfjs_pose_squats").glob("*.mp4")),
    ]


def _label(path: Path) -> str:
    return f"{path.parent.name}/{path.stem}"


def _pixels(run) -> np.ndarray:
    return np.array([t.pose.pixels for t in run.tracked])


def _tile(image: np.ndarray, height: int = 150) -> np.ndarray:
    import cv2

    return cv2.resize(image, None, fx=height / image.shape[0], fy=height / image.shape[0])


def _sheet_row(path: Path, thesis, reference, blazepose) -> np.ndarray:
    """Four frames of the thesis backend with BlazePose's hands marked, then BlazePose."""
    import cv2

    from recogniser.joints import JOINTS
    from tracker.camera.overlay import draw_overlay

    n = len(thesis.tracked)
    picks = [round(n * f) for f in (0.15, 0.38, 0.62, 0.85)]
    tiles = []
    for i in picks:
        t = thesis.tracked[i]
        image = draw_overlay(t.frame.image, t.pose, t.front, "thesis")
        size = max(8, round(min(image.shape[:2]) / 24))
        for hand, colour in (("hand_left", (0, 255, 255)), ("hand_right", (0, 255, 0))):
            p = reference[i, JOINTS.index(hand)]
            if np.isfinite(p).all():
                cv2.drawMarker(image, (round(p[0]), round(p[1])), colour, cv2.MARKER_CROSS,
                               size, max(1, size // 6))  # fmt: skip
        tiles.append(_tile(image))
    t = blazepose.tracked[picks[1]]
    tiles.append(_tile(draw_overlay(t.frame.image, t.pose, None, "blazepose")))
    row = np.hstack(tiles)
    cv2.putText(row, _label(path), (6, row.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (0, 255, 255), 1)  # fmt: skip
    return row


def _write_sheets(rows: dict[str, list[np.ndarray]]) -> None:
    import cv2

    OUT.mkdir(parents=True, exist_ok=True)
    for name, images in rows.items():
        width = max(r.shape[1] for r in images)
        padded = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0))) for r in images]
        cv2.imwrite(str(OUT / f"contact_{name}.png"), np.vstack(padded))


def _agreement_rows(name: str, path: Path, run, reference: np.ndarray) -> list[dict]:
    from tracker.camera.evaluation import hand_agreement, person_agreement

    hands = hand_agreement(_pixels(run), reference)
    person = person_agreement(
        _pixels(run), reference, np.array([t.pose.tracked for t in run.tracked])
    )
    met = hands["hand_frames"] > 0 and hands["within_half"] >= 0.9 and hands["beyond_one"] <= 0.02
    return [
        _row(
            f"{name}: {_label(path)}: hands within half a shoulder width of BlazePose's / beyond "
            f"one ({hands['hand_frames']} hand-frames, coverage {hands['coverage']:.0%}, "
            f"{hands['unconfirmed']} unconfirmed; tracked {person['tracked']:.0%} of frames, "
            f"{person['on_person']:.0%} of them on the person){' - target met' if met else ''}",
            f"{hands['within_half']:.1%} / {hands['beyond_one']:.1%}"
            if hands["hand_frames"]
            else "no hand said",
            "",
            COMMAND,
        )
    ]


def measure(quick: bool = False) -> list[dict]:
    """Every clip through BlazePose, thesis and flat; rows and contact sheets."""
    from tracker.camera.backends import BackendOptions, BackendUnavailable, make_backend

    if not VIDEO.is_dir():
        return [_row("shared video data", "absent", "", COMMAND)]
    _pin_one_core()
    try:
        blazepose = make_backend("blazepose").backend
    except BackendUnavailable as error:
        return [_row("BlazePose (the reference): not run", str(error).splitlines()[0], "", "")]
    rows: list[dict] = []
    names = ("thesis", "flat")
    totals: dict[str, list] = {name: [] for name in names}
    sheets: dict[str, list[np.ndarray]] = {"intel_asl_gestures": [], "other_clips": []}
    started = time.perf_counter()
    try:
        for path in clips():
            if quick and path.stem not in QUICK:
                continue
            reference_run = _track(blazepose, path)
            reference = _pixels(reference_run)
            for name in names:
                # A fresh backend per clip, as `pantomime track --video CLIP` starts: a reset
                # keeps the skin model, learnt on the previous clip's person.
                try:
                    backend = make_backend(name).backend
                except BackendUnavailable as error:
                    rows.append(_row(f"{name}: not run", str(error).splitlines()[0], "", ""))
                    continue
                run = _track(backend, path)
                rows += _agreement_rows(name, path, run, reference)
                totals[name].append((_pixels(run), reference))
                if name == "thesis":
                    sheet = "intel_asl_gestures" if "intel" in path.parent.name else "other_clips"
                    sheets[sheet].append(_sheet_row(path, run, reference, reference_run))
            if "jhmdb" in path.parent.name:
                small_face = make_backend("thesis", BackendOptions(min_face=12.0)).backend
                run = _track(small_face, path)
                rows += _agreement_rows("thesis --min-face 12", path, run, reference)
    finally:
        blazepose.close()
    rows += _pooled(totals)
    _write_sheets({k: v for k, v in sheets.items() if v})
    rows.append(_row("bench wall time", time.perf_counter() - started, "s", COMMAND))
    return rows


def _pooled(totals: dict[str, list]) -> list[dict]:
    from tracker.camera.evaluation import hand_agreement

    rows = []
    for name, pairs in totals.items():
        if not pairs:
            continue
        hands = hand_agreement(
            np.concatenate([p for p, _ in pairs]), np.concatenate([r for _, r in pairs])
        )
        rows.append(
            _row(
                f"{name}: every clip pooled: hands within half a shoulder width / beyond one "
                f"({hands['hand_frames']} hand-frames, coverage {hands['coverage']:.0%})",
                f"{hands['within_half']:.1%} / {hands['beyond_one']:.1%}",
                "",
                COMMAND,
            )
        )
    return rows


def measure_at(revision: str, quick: bool = False) -> list[dict]:
    """:func:`measure` run on another commit's tracker, in a child process."""
    import json
    import os
    import subprocess
    import sys
    import tempfile

    from .tracker_bench import REPO

    with tempfile.TemporaryDirectory() as folder:
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", revision, "tracker", "recogniser", "contract"],
            capture_output=True,
            check=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
        here = REPO / "tracker" / "camera" / "evaluation.py"  # the measure, not the tracker
        (Path(folder) / "tracker" / "camera" / "evaluation.py").write_text(here.read_text())
        out = Path(folder) / "rows.json"
        # The other tracker first on the path (before the working directory, this tree,
        # which `python -c` puts first); bench itself is only here.
        code = (
            f"import json, sys; sys.path.insert(0, {folder!r}); import tracker; "
            f"assert tracker.__file__.startswith({folder!r}), tracker.__file__; "
            "from bench.tracker_agreement_bench import measure; "
            f"json.dump(measure({quick!r}), open({str(out)!r}, 'w'))"
        )
        from tracker.camera.blazepose import ENV_VAR, find_python

        env = {**os.environ, ENV_VAR: str(find_python())}  # the reference: this tree's
        subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, check=True)
        rows = json.loads(out.read_text())
    command = f"{COMMAND} --against {revision}"
    return [{**r, "quantity": f"at {revision}: {r['quantity']}", "command": command} for r in rows]


if __name__ == "__main__":
    import argparse

    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--against", help="measure another commit's tracker instead")
    args = parser.parse_args()
    rows = measure_at(args.against, args.quick) if args.against else measure(args.quick)
    print(table(rows), flush=True)
