"""Issue 3's numbers: latency ours vs DTW-1NN vs MiniRocket, NATOPS, false command rate.

* Per-window latency: one window at a time (as the stream asks), the same 200 prepared
  quadrotor windows for every classifier, all trained on the same 500-flight library:
  ours as the stream runs it (:class:`recogniser.model.BehaviourModel`) and as the scikit-learn
  pipeline, aeon's DTW-1NN (full window) and MiniRocket. Median and p99, and ratios.
* NATOPS (fixed 180/180 split): ours (stacked PCA + bias-compensated KNN on all 24
  dimensions, ``k``/``d`` by inner 3-fold CV on the training split; and the pantomime front
  end, one isolated hand) against DTW-1NN and MiniRocket, accuracy and fit/predict time
  (numba kernels compiled beforehand on a small slice, so a cold cache does not count).
* False command rate: every MSRC-12 sequence and UTKinect take streamed through the
  decision maker trained on the synthetic robot behaviours; nobody there mimes a quadrotor,
  so every emitted behaviour is a false command. Minutes are *tracked* minutes (frame gaps
  longer than the config's ``max_gap`` are not counted: the stream sees nobody then).
* Quadrotor 5-fold x 10 with and without bias compensation.

Run: ``python -m bench.eval_bench [--quick]`` (prints a markdown table).
"""

from __future__ import annotations

import functools
import time
import warnings
from pathlib import Path

import numpy as np
from sklearn.pipeline import Pipeline

from contract.fitted import shipped_rejection
from recogniser.classifier import BiasCompensatedKNN
from recogniser.evaluation import (
    count_false_commands,
    evaluate,
    kfold_splits,
    merge_false_commands,
    select_parameters,
)
from recogniser.features import StackedPCA
from recogniser.model import BehaviourModel
from recogniser.pipeline import (
    RecogniserConfig,
    fit_library,
    make_classifier,
    prepare_flights,
    prepare_gesture,
)
from recogniser.streaming import run_stream
from recogniser.synthetic_flights import synthetic_behaviours

COMMAND = "python -m bench.eval_bench"
DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data"


def _row(quantity: str, value, unit: str, command: str = COMMAND) -> dict:
    if isinstance(value, float):
        value = round(value, 4 if abs(value) < 10 else 1)
    return {"quantity": quantity, "value": value, "unit": unit, "command": command}


REPEATS = 5  # NATOPS fit/predict timings are medians over this many runs


def _per_call(
    functions: dict[str, tuple], windows: int, interleaved: bool
) -> dict[str, np.ndarray]:
    """Seconds per call of each ``name -> (function, inputs)`` on one window at a time.

    Back to back (``interleaved=False``): all windows through one classifier, then the next;
    its data and code stay in the CPU caches, as in a service busy with one model.
    Interleaved: the classifiers take turns window by window, so each call finds the caches
    filled by the others (as in a service that does other work between windows), and a slow
    spell of the shared VM lands on all of them alike.
    """
    seconds: dict[str, list[float]] = {name: [] for name in functions}
    turns = (
        [(i, name) for i in range(windows) for name in functions]
        if interleaved
        else [(i, name) for name in functions for i in range(windows)]
    )
    for i, name in turns:
        function, inputs = functions[name]
        start = time.perf_counter()
        function(inputs[i : i + 1])
        seconds[name].append(time.perf_counter() - start)
    return {name: np.array(s) for name, s in seconds.items()}


def latency(quick: bool) -> list[dict]:
    from aeon.classification.convolution_based import MiniRocketClassifier
    from aeon.classification.distance_based import KNeighborsTimeSeriesClassifier

    config = RecogniserConfig()
    library = synthetic_behaviours(100, random_state=0)
    X = prepare_flights(library, config)
    y = np.array([t.label for t in library])
    windows = prepare_flights(synthetic_behaviours(10 if quick else 40, random_state=1), config)
    pipeline = make_classifier(config).fit(X, y)
    lean = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    paths = np.transpose(windows, (0, 2, 1))  # the lean model takes (n, l, d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dtw = KNeighborsTimeSeriesClassifier(distance="dtw", n_neighbors=1).fit(X, y)
        rocket = MiniRocketClassifier(random_state=0).fit(X, y)
        for model in (dtw, rocket):
            model.predict(windows[:1])  # compile numba kernels outside the timing
        classifiers = {
            "ours (lean, as streamed)": (lean.posteriors, paths),
            "ours (scikit-learn pipeline)": (pipeline.predict, windows),
            "DTW-1NN": (dtw.predict, windows),
            "MiniRocket": (rocket.predict, windows),
        }
        runs = {
            mode: _per_call(classifiers, len(windows), interleaved=mode == "interleaved")
            for mode in ("back to back", "interleaved")
        }
    rows = []
    for mode, timings in runs.items():
        base = np.median(timings["ours (lean, as streamed)"])
        for name, seconds in timings.items():
            label = f"per-window latency ({mode}), {name}"
            rows.append(_row(f"{label}, median", 1e6 * np.median(seconds), "us"))
            rows.append(_row(f"{label}, p99", 1e6 * np.quantile(seconds, 0.99), "us"))
            if not name.startswith("ours (lean"):
                ratio = round(float(np.median(seconds) / base), 1)
                rows.append(
                    _row(f"latency ratio ({mode}) {name} / ours (lean), median", ratio, "x")
                )
    rows.append(
        _row("latency windows (library 500 flights, l = 32, d = 3)", len(windows), "windows")
    )
    return rows


def natops(quick: bool) -> list[dict]:
    from aeon.classification.convolution_based import MiniRocketClassifier
    from aeon.classification.distance_based import KNeighborsTimeSeriesClassifier

    from tracker.importers import load_natops, load_natops_array

    folder = DATA / "NATOPS_UEA"
    X_train, y_train = load_natops_array(folder / "NATOPS_TRAIN.ts")
    X_test, y_test = load_natops_array(folder / "NATOPS_TEST.ts")
    if quick:
        X_train, y_train, X_test, y_test = X_train[::3], y_train[::3], X_test[::3], y_test[::3]
    config = RecogniserConfig()

    def ours(d: int, k: int) -> Pipeline:
        return Pipeline(
            [("features", StackedPCA(n_modes=d)), ("knn", BiasCompensatedKNN(n_neighbors=k))]
        )

    grid = [{"d": d, "k": k} for d in (1, 2, 3, 4, 6) for k in (1, 3, 5, 9)]
    best, _ = select_parameters(ours, grid, X_train, y_train, 3, 0)
    tracks_train = load_natops(folder / "NATOPS_TRAIN.ts")
    tracks_test = load_natops(folder / "NATOPS_TEST.ts")
    if quick:
        tracks_train, tracks_test = tracks_train[::3], tracks_test[::3]
    hands_train = np.stack([prepare_gesture(t, config).T for t in tracks_train])
    hands_test = np.stack([prepare_gesture(t, config).T for t in tracks_test])
    candidates = {
        f"ours, 24 dims (m={best['d']}, d={24 * best['d']}, k={best['k']})": (
            lambda: ours(**best),
            X_train,
            X_test,
        ),
        "ours, pantomime front end (one hand, m=2, k=9)": (
            lambda: make_classifier(config),
            hands_train,
            hands_test,
        ),
        "DTW-1NN": (
            lambda: KNeighborsTimeSeriesClassifier(distance="dtw", n_neighbors=1),
            X_train,
            X_test,
        ),
        "MiniRocket": (lambda: MiniRocketClassifier(random_state=0), X_train, X_test),
    }
    rows = []
    for name, (make, train, test) in candidates.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # aeon compiles numba kernels per data shape on first use (10 s for MiniRocket on
            # 24 channels, unless a cache from an earlier run exists): compile them on a
            # small slice first, so the times are the method's, whatever the cache holds.
            few = np.concatenate([np.flatnonzero(y_train == c)[:2] for c in np.unique(y_train)])
            make().fit(train[few], y_train[few]).predict(test[:2])
            fit_s, predict_s = [], []
            for _ in range(REPEATS):  # the median of a few runs: one run is at the OS's mercy
                start = time.perf_counter()
                model = make().fit(train, y_train)
                fitted = time.perf_counter()
                predicted = model.predict(test)
                fit_s.append(fitted - start)
                predict_s.append(time.perf_counter() - fitted)
        rows.append(
            _row(f"NATOPS accuracy, {name}", 100 * float(np.mean(predicted == y_test)), "%")
        )
        rows.append(_row(f"NATOPS fit time, {name} (median of {REPEATS})", np.median(fit_s), "s"))
        rows.append(
            _row(f"NATOPS predict time, {name} (median of {REPEATS})", np.median(predict_s), "s")
        )
    rows.append(_row("NATOPS split", f"{len(y_train)}/{len(y_test)}", "train/test"))
    return rows


def _tracked_minutes(times: np.ndarray, max_gap: float) -> float:
    steps = np.diff(times)
    return float(steps[steps <= max_gap].sum() / 60.0)


def false_commands(quick: bool) -> tuple[list[dict], dict]:
    from tracker.importers import load_msrc12, load_utkinect

    pipeline, config = fit_library(synthetic_behaviours(100, random_state=0))
    model = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    sources = {
        "MSRC-12": (sorted((DATA / "MSRC12" / "data").glob("*.csv.xz")), load_msrc12),
        "UTKinect": (
            sorted((DATA / "UTKinect_Action3D" / "joints").glob("joints_s*_e*.txt")),
            load_utkinect,
        ),
    }
    rows, details = [], {}
    for dataset, (files, load) in sources.items():
        if quick:
            files = files[:: max(1, len(files) // 6)][:6]
        counts, recorded = [], 0.0
        for file in files:
            track = load(file)
            decisions, _ = run_stream(track, model, config)
            counts.append(
                count_false_commands(decisions, _tracked_minutes(track.times, config.max_gap))
            )
            recorded += track.duration / 60.0
        total = merge_false_commands(counts)
        details[dataset] = {**total, "recorded_minutes": recorded}
        behaviours = ", ".join(f"{b} {n}" for b, n in total["behaviours"].items()) or "none"
        rows += [
            _row(f"false commands, {dataset}: recordings", total["recordings"], "recordings"),
            _row(f"false commands, {dataset}: tracked motion", total["minutes"], "min"),
            _row(
                f"false commands, {dataset}: commands ({behaviours})", total["commands"], "commands"
            ),
            _row(f"false command rate, {dataset}", total["commands_per_minute"], "commands/min"),
        ]
    return rows, details


def quadrotor(quick: bool) -> list[dict]:
    config = RecogniserConfig()
    library = synthetic_behaviours(100, random_state=0)
    X = prepare_flights(library, config)
    y = np.array([t.label for t in library])
    splits = kfold_splits(y, 5, 2 if quick else 10, random_state=0)
    rows = []
    for compensate in (True, False):
        cfg = RecogniserConfig(compensate=compensate)
        result = evaluate(functools.partial(make_classifier, cfg), X, y, splits)
        name = "with" if compensate else "without"
        rows.append(
            _row(
                f"quadrotor 5-fold x {len(splits) // 5} accuracy, {name} bias compensation",
                f"{100 * result['accuracy_mean']:.1f} +- {100 * result['accuracy_std']:.1f}",
                "%",
            )
        )
        rows.append(
            _row(
                f"quadrotor balanced accuracy, {name} bias compensation",
                100 * result["balanced_accuracy_mean"],
                "%",
            )
        )
    return rows


def measure(quick: bool = False) -> list[dict]:
    """Every number of this benchmark as rows (quantity, value, unit, command)."""
    rows = latency(quick)
    if (DATA / "NATOPS_UEA").is_dir():
        rows += natops(quick)
    if (DATA / "MSRC12").is_dir():
        rows += false_commands(quick)[0]
    rows += quadrotor(quick)
    if quick:
        for row in rows:
            row["command"] = f"{COMMAND} --quick"
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
