"""The thesis's chapter-2 numbers (seed tables 2.1-2.4) and how our rows are set beside them.

:data:`SEED` holds, per dataset and row, the seed's accuracy (%), its spread (% or None for
a hold-out), and the k and d it reported. :func:`format_table` prints our rows next to them
and marks those that differ by more than the seed's spread.
"""

from __future__ import annotations

from typing import Any

from . import reports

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
