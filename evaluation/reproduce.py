"""The seed's chapter-2 tables and figure 2.3, beside our numbers.

Tables (seed section 2.6), each with the seed's protocol:

* 2.3 Japanese vowels: hold-out, the archive's 270 training / 370 test utterances. The data
  ships inside aeon (``aeon.datasets.load_japanese_vowels``, offline). Utterances have 7-29
  frames of 12 cepstral coefficients; each is resampled by linear interpolation to
  ``--vowel-length`` (default 20) frames, since every decomposition needs one length.
* 2.4 Quadrotor behaviours: stratified 5-fold x 10 on the synthetic behaviour set
  (:func:`recogniser.synthetic_flights.synthetic_behaviours`, 100 flights per behaviour by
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

from recogniser.classifier import BiasCompensatedKNN
from recogniser.evaluation import (
    EvaluationError,
    evaluate,
    select_parameters,
    separability_curves,
)
from recogniser.features import CanonicalVariates, StackedPCA, VectorisedPCA

from . import reports
from .datasets import dataset
from .seed_tables import SEED, TITLES, format_table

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


def _arguments(args: argparse.Namespace) -> str:
    words = [f"--tables {args.tables}", f"--repeats {args.repeats}", f"--seed {args.seed}"]
    words.append(f"--flights {args.flights}")
    for name in ("auslan", "characters"):
        if getattr(args, name):
            words.append(f"--{name} {getattr(args, name)}")
    return " ".join(words)
