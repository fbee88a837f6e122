"""``pantomime reproduce``: the seed's chapter-2 tables and figure 2.3, beside our numbers.

Tables (seed section 2.6), each with the seed's protocol:

* 2.3 Japanese vowels: hold-out, the archive's 270 training / 370 test utterances. The data
  ships inside aeon (``aeon.datasets.load_japanese_vowels``, offline). Utterances have 7-29
  frames of 12 cepstral coefficients; each is resampled by linear interpolation to
  ``--vowel-length`` (default 20) frames, since every decomposition needs one length.
* 2.4 Quadrotor behaviours: stratified 5-fold x 10 on the synthetic behaviour set
  (:func:`recogniser.behaviours.synthetic_behaviours`, 100 flights per behaviour by
  default), each flight prepared as the recogniser prepares flights (resampled to 32
  samples, start removed, unit extent). The seed's own set is not published, so only the
  protocol is the seed's, not the data.
* 2.1 Auslan and 2.2 character trajectories need data that is not offline here: pass
  ``--auslan PATH`` / ``--characters PATH`` (a ``.ts`` file, or a folder whose ``*.ts``
  files are all read and pooled) to run them with 5-fold x 10 and 2-fold x 10.

Rows: canonical variates, proposed-stacking PCA and traditional PCA, each followed by KNN,
LDA and a decision tree, then DTW-1NN (aeon, full warping window: it costs seconds here,
so no constraint is needed), plus our recogniser's classifier (proposed PCA + bias-
compensated KNN) for reference. ``k`` and ``d`` are chosen as the seed did, per dataset
and "best on the data", made precise: by a 3-fold stratified inner CV on the training part
of the first outer split (the whole training set for the hold-out), over the grids
:data:`MODE_GRID`, :data:`COMPONENT_GRID` and :data:`K_GRID`. The chosen values are printed.

Figure 2.3: geometric separability against effective dimensionality for PCA, SVD, NMF and
CV with the proposed and traditional stackings, one panel per dataset, saved as a PNG.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import Pipeline
from sklearn.tree import DecisionTreeClassifier

from recogniser.behaviours import synthetic_behaviours
from recogniser.classifier import BiasCompensatedKNN
from recogniser.evaluation import (
    EvaluationError,
    evaluate,
    holdout_splits,
    kfold_splits,
    select_parameters,
    separability_curves,
)
from recogniser.features import CanonicalVariates, StackedPCA, VectorisedPCA
from recogniser.pipeline import RecogniserConfig, prepare_flights
from service import reports

MODE_GRID: tuple[int, ...] = (1, 2, 3, 4, 6, 8)
"""Temporal modes m tried for the proposed stacking (d = m x channels)."""
COMPONENT_GRID: tuple[int, ...] = (2, 3, 4, 5, 6, 8, 12, 16, 24, 32, 48, 64, 86)
"""Components tried for the traditional stacking and canonical variates (d)."""
K_GRID: tuple[int, ...] = (1, 3, 5, 7, 9, 11, 13, 15, 17)
"""Neighbours tried for the KNN back end."""
SEPARABILITY_MODES = (1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 24, 32, 48)
QUICK_GRIDS: dict[str, tuple[int, ...]] = {
    "modes": (1, 2, 3),
    "components": (3, 5, 8),
    "k": (1, 5, 9),
}
"""Reduced grids of ``--quick`` (tests, smoke runs)."""

DECOMPOSITIONS = ("CV", "Proposed PCA", "Traditional PCA")
BACK_ENDS = ("KNN", "LDA", "DT")

# The seed's numbers (accuracy %, spread % or None, k, d), tables 2.1-2.4.
SEED: dict[str, dict[str, tuple[float, float | None, int | None, int]]] = {
    "auslan": {
        "CV KNN": (92.2, 1.2, 1, 30),
        "CV LDA": (97.4, 0.7, None, 40),
        "CV DT": (73.7, 2.4, None, 36),
        "Proposed PCA KNN": (95.1, 0.8, 4, 66),
        "Proposed PCA LDA": (95.1, 1.0, None, 66),
        "Proposed PCA DT": (80.9, 1.9, None, 66),
        "Traditional PCA KNN": (52.8, 2.3, 4, 14),
        "Traditional PCA LDA": (61.9, 2.4, None, 14),
        "Traditional PCA DT": (70.7, 1.8, None, 14),
        "DTW": (73.7, 1.7, None, 0),
    },
    "characters": {
        "CV KNN": (98.4, 0.3, 1, 24),
        "CV LDA": (98.7, 0.4, None, 24),
        "CV DT": (92.4, 0.8, None, 24),
        "Proposed PCA KNN": (93.5, 1.0, 10, 24),
        "Proposed PCA LDA": (94.0, 0.7, None, 24),
        "Proposed PCA DT": (90.0, 1.0, None, 24),
        "Traditional PCA KNN": (95.9, 0.5, 10, 17),
        "Traditional PCA LDA": (96.3, 0.6, None, 17),
        "Traditional PCA DT": (86.9, 1.2, None, 17),
        "DTW": (97.1, 0.3, None, 0),
    },
    "vowels": {
        "CV KNN": (95.9, None, 4, 8),
        "CV LDA": (96.5, None, None, 33),
        "CV DT": (87.6, None, None, 71),
        "Proposed PCA KNN": (55.4, None, 17, 86),
        "Proposed PCA LDA": (79.5, None, None, 86),
        "Proposed PCA DT": (48.6, None, None, 86),
        "Traditional PCA KNN": (94.6, None, 6, 86),
        "Traditional PCA LDA": (95.9, None, None, 86),
        "Traditional PCA DT": (74.9, None, None, 86),
        "DTW": (95.7, None, None, 0),
    },
    "quadrotor": {
        "CV KNN": (73.8, 4.4, 1, 6),
        "CV LDA": (98.0, 1.5, None, 6),
        "CV DT": (70.5, 3.8, None, 6),
        "Proposed PCA KNN": (97.1, 1.2, 9, 6),
        "Proposed PCA LDA": (99.8, 0.3, None, 6),
        "Proposed PCA DT": (95.8, 1.6, None, 6),
        "Traditional PCA KNN": (69.4, 2.6, 3, 5),
        "Traditional PCA LDA": (78.7, 4.0, None, 5),
        "Traditional PCA DT": (67.4, 4.4, None, 5),
        "DTW": (94.2, 1.5, None, 0),
    },
}
TITLES = {
    "auslan": "Table 2.1: Auslan (5-fold x 10)",
    "characters": "Table 2.2: character trajectories (2-fold x 10)",
    "vowels": "Table 2.3: Japanese vowels (hold-out 270/370)",
    "quadrotor": "Table 2.4: quadrotor behaviours (5-fold x 10)",
}
FOLDS = {"auslan": 5, "characters": 2, "quadrotor": 5}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--tables",
        default="2.1,2.2,2.3,2.4",
        help="comma-separated tables to run (2.1 and 2.2 need --auslan / --characters)",
    )
    parser.add_argument("--auslan", help="Auslan data: a .ts file or a folder of .ts files")
    parser.add_argument("--characters", help="character trajectories: .ts file or folder")
    parser.add_argument("--repeats", type=int, default=10, help="k-fold repeats")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--flights", type=int, default=100, help="quadrotor flights per class")
    parser.add_argument("--vowel-length", type=int, default=20)
    parser.add_argument("--no-figure", action="store_true", help="skip figure 2.3")
    parser.add_argument("--no-dtw", action="store_true", help="skip the DTW-1NN rows")
    parser.add_argument("--out", default="out/reproduce", help="folder for JSON and PNG")
    parser.add_argument(
        "--quick", action="store_true", help="table 2.4 only, 2 repeats, 40 flights per class"
    )
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    try:
        report, text = reproduce(args)
    except (ValueError, OSError) as error:
        print(f"pantomime reproduce: {error}", file=sys.stderr)
        return 2
    print(text)
    out = Path(args.out)
    reports.write_json(out / "reproduce.json", report)
    print(f"\nwrote {out / 'reproduce.json'}")
    return 0


def reproduce(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    if args.quick:
        args.tables, args.repeats, args.flights = "2.4", min(args.repeats, 2), min(args.flights, 40)
    wanted = {t.strip() for t in args.tables.split(",") if t.strip()}
    unknown = wanted - {"2.1", "2.2", "2.3", "2.4"}
    if unknown:
        raise EvaluationError(f"unknown table(s) {', '.join(sorted(unknown))}; choose 2.1-2.4")
    names = {"2.1": "auslan", "2.2": "characters", "2.3": "vowels", "2.4": "quadrotor"}
    report: dict[str, Any] = {
        "command": "pantomime reproduce " + _arguments(args),
        "environment": reports.environment(),
        "selection": {
            "method": "3-fold stratified inner CV on the first outer training split",
            "mode_grid": list(MODE_GRID),
            "component_grid": list(COMPONENT_GRID),
            "k_grid": list(K_GRID),
        },
        "tables": {},
        "unavailable": {},
    }
    texts = []
    panels: dict[str, list[dict[str, Any]]] = {}
    for table in sorted(wanted):
        name = names[table]
        path = getattr(args, name, None) if name in ("auslan", "characters") else None
        if name in ("auslan", "characters") and not path:
            message = (
                f"{TITLES[name]}: not run, the data is not available offline; pass "
                f"--{name} PATH (a .ts file or folder) to run it"
            )
            report["unavailable"][name] = message
            texts.append(message)
            continue
        X, y, splits, protocol = dataset(name, args, path)
        started = time.perf_counter()
        rows = table_rows(
            X, y, splits, args.seed, not args.no_dtw, not args.no_progress, name, args.quick
        )
        report["tables"][name] = {
            "title": TITLES[name],
            "protocol": protocol,
            "n_cases": len(y),
            "shape": list(X.shape),
            "seconds": time.perf_counter() - started,
            "rows": rows,
        }
        texts.append(format_table(name, rows, protocol))
        if not args.no_figure:
            fit = splits[0][0] if name == "vowels" else np.arange(len(y))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                modes = SEPARABILITY_MODES[:6] if args.quick else SEPARABILITY_MODES
                panels[name] = separability_curves(X[fit], y[fit], modes, args.seed)
    if panels:
        png = reports.save_separability_png(
            Path(args.out) / "figure_2_3.png",
            {TITLES[n].split(": ")[1]: c for n, c in panels.items()},
            "Figure 2.3: geometric separability",
        )
        report["figure_2_3"] = {"png": str(png), "curves": panels}
        texts.append(f"Figure 2.3 written to {png}")
    return report, "\n\n".join(texts)


def dataset(name: str, args: argparse.Namespace, path: str | None):
    """``X (n, d, l)``, labels, outer splits and a protocol description for one table."""
    if name == "quadrotor":
        library = synthetic_behaviours(args.flights, random_state=args.seed)
        X = prepare_flights(library, RecogniserConfig())
        y = np.array([t.label for t in library])
        splits = kfold_splits(y, FOLDS[name], args.repeats, args.seed)
        return X, y, splits, f"stratified 5-fold x {args.repeats}, seed {args.seed}"
    if name == "vowels":
        from aeon.datasets import load_japanese_vowels

        train, y_train = load_japanese_vowels(split="train")
        test, y_test = load_japanese_vowels(split="test")
        X = resample_cases([*train, *test], args.vowel_length)
        y = np.concatenate([y_train, y_test]).astype(str)
        splits = holdout_splits(len(train), len(test))
        return X, y, splits, f"hold-out {len(train)}/{len(test)}, resampled to {args.vowel_length}"
    if path is None:
        raise EvaluationError(f"{TITLES[name]} needs --{name} PATH")
    X, y = load_ts(path, args.vowel_length if name == "auslan" else 60)
    splits = kfold_splits(y, FOLDS[name], args.repeats, args.seed)
    return X, y, splits, f"stratified {FOLDS[name]}-fold x {args.repeats}, seed {args.seed}"


def resample_cases(cases, length: int) -> np.ndarray:
    """Unequal-length cases ``(d, l_i)`` linearly interpolated onto ``length`` samples."""
    out = []
    for case in cases:
        case = np.asarray(case, dtype=float)
        source = np.linspace(0.0, 1.0, case.shape[1])
        target = np.linspace(0.0, 1.0, length)
        out.append(np.stack([np.interp(target, source, channel) for channel in case]))
    return np.stack(out)


def load_ts(path: str, length: int) -> tuple[np.ndarray, np.ndarray]:
    """Every case of a ``.ts`` file (or of all ``.ts`` files in a folder), resampled."""
    from aeon.datasets import load_from_ts_file

    source = Path(path)
    files = sorted(source.glob("*.ts")) if source.is_dir() else [source]
    if not files or not all(f.is_file() for f in files):
        raise EvaluationError(f"{path}: no .ts file found")
    cases: list = []
    labels: list[str] = []
    for file in files:
        X, y = load_from_ts_file(str(file))
        cases.extend(list(X))
        labels.extend(np.asarray(y).astype(str))
    cases = [np.asarray(c, dtype=float) for c in cases]
    cases = [c[:, np.isfinite(c).all(axis=0)] for c in cases]  # unequal length padded by NaN
    return resample_cases(cases, length), np.asarray(labels)


def _features(decomposition: str, d: int, channels: int):
    if decomposition == "Proposed PCA":
        return StackedPCA(n_modes=max(1, d // channels))
    if decomposition == "Traditional PCA":
        return VectorisedPCA(n_components=d)
    return CanonicalVariates(n_components=d)


def _back_end(back_end: str, k: int, seed: int):
    if back_end == "KNN":
        return KNeighborsClassifier(n_neighbors=k)
    if back_end == "LDA":
        return LinearDiscriminantAnalysis()
    if back_end == "DT":
        return DecisionTreeClassifier(random_state=seed)
    return BiasCompensatedKNN(n_neighbors=k)


def make_pipeline(
    decomposition: str, back_end: str, channels: int, seed: int
) -> Callable[..., Pipeline]:
    def make(d: int, k: int = 1) -> Pipeline:
        return Pipeline(
            [
                ("features", _features(decomposition, d, channels)),
                ("back_end", _back_end(back_end, k, seed)),
            ]
        )

    return make


def parameter_grid(
    decomposition: str, back_end: str, X: np.ndarray, n_train: int, quick: bool = False
):
    _, channels, length = X.shape
    modes, components, ks = MODE_GRID, COMPONENT_GRID, K_GRID
    if quick:
        modes, components, ks = QUICK_GRIDS["modes"], QUICK_GRIDS["components"], QUICK_GRIDS["k"]
    if decomposition == "Proposed PCA":
        dims = [m * channels for m in modes if m <= length]
    else:
        dims = [c for c in components if c < min(n_train, channels * length)]
    ks = ks if back_end in ("KNN", "Ours") else (1,)
    return [{"d": d, "k": k} for d in dims for k in ks]


def table_rows(
    X: np.ndarray,
    y: np.ndarray,
    splits,
    seed: int,
    with_dtw: bool,
    show_progress: bool,
    name: str,
    quick: bool = False,
) -> list[dict[str, Any]]:
    """Select ``k``/``d`` per row on the first training split, then run every split."""
    channels = X.shape[1]
    first_train = splits[0][0]
    combos = [(dec, be) for dec in DECOMPOSITIONS for be in BACK_ENDS]
    combos.append(("Proposed PCA", "Ours"))
    rows = []
    for decomposition, back_end in reports.progress(combos, f"{name} rows", show_progress):
        make = make_pipeline(decomposition, back_end, channels, seed)
        grid = parameter_grid(decomposition, back_end, X, len(first_train), quick)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # collinear LDA features, tiny CV eigenvalues
            best, _ = select_parameters(make, grid, X[first_train], y[first_train], 3, seed)
            result = evaluate(functools.partial(make, **best), X, y, splits)
        label = f"{decomposition} {back_end}"
        if back_end == "Ours":
            label = "Proposed PCA + bias-compensated KNN (ours)"
        rows.append(_row(name, label, result, best, back_end in ("KNN", "Ours")))
    if with_dtw:
        rows.append(_row(name, "DTW", dtw_result(X, y, splits), None, False))
    return rows


def dtw_result(X: np.ndarray, y: np.ndarray, splits) -> dict[str, Any]:
    from aeon.classification.distance_based import KNeighborsTimeSeriesClassifier

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba type-safety chatter
        return evaluate(
            lambda: KNeighborsTimeSeriesClassifier(distance="dtw", n_neighbors=1), X, y, splits
        )


def _row(
    name: str, label: str, result: dict[str, Any], best: dict | None, has_k: bool
) -> dict[str, Any]:
    seed_row = SEED[name].get(label)
    ours = 100 * result["accuracy_mean"]
    row = {
        "row": label,
        "k": best["k"] if best and has_k else None,
        "d": best["d"] if best else None,
        "accuracy": ours,
        "std": 100 * result["accuracy_std"],
        "balanced_accuracy": 100 * result["balanced_accuracy_mean"],
        "fit_seconds": result["fit_seconds"],
        "predict_seconds": result["predict_seconds"],
        "seed": None,
        "seed_std": None,
        "seed_k": None,
        "seed_d": None,
        "beyond_spread": None,
    }
    if seed_row is not None:
        accuracy, spread, k, d = seed_row
        row.update(seed=accuracy, seed_std=spread, seed_k=k, seed_d=d or None)
        # Without a reported spread (hold-out), one point is taken as the tolerance.
        tolerance = spread if spread is not None else 1.0
        row["beyond_spread"] = bool(abs(ours - accuracy) > tolerance)
    return row


def format_table(name: str, rows: list[dict[str, Any]], protocol: str) -> str:
    def params(k, d):
        return ", ".join(p for p in (f"k={k}" if k else "", f"d={d}" if d else "") if p) or "-"

    body = []
    for r in rows:
        ours = f"{r['accuracy']:.1f} +- {r['std']:.1f}"
        seed = "-"
        if r["seed"] is not None:
            seed = f"{r['seed']:.1f}" + (f" +- {r['seed_std']:.1f}" if r["seed_std"] else "")
        flag = "*" if r["beyond_spread"] else ""
        body.append(
            [
                r["row"],
                params(r["k"], r["d"]),
                ours + flag,
                params(r["seed_k"], r["seed_d"]) if r["seed"] is not None else "-",
                seed,
                f"{r['fit_seconds'] + r['predict_seconds']:.1f}",
            ]
        )
    headers = ["row", "ours: k, d", "ours %", "seed: k, d", "seed %", "seconds"]
    note = "* differs from the seed by more than its reported spread (1 point for hold-out)"
    return f"{TITLES[name]}; ours: {protocol}\n{reports.table(headers, body)}\n{note}"


def _arguments(args: argparse.Namespace) -> str:
    words = [f"--tables {args.tables}", f"--repeats {args.repeats}", f"--seed {args.seed}"]
    words.append(f"--flights {args.flights}")
    for name in ("auslan", "characters"):
        if getattr(args, name):
            words.append(f"--{name} {getattr(args, name)}")
    return " ".join(words)
