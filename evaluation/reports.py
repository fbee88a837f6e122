"""Presenting evaluation results: text tables, PNG figures, JSON reports, progress bars.

The numbers come from :mod:`recogniser.evaluation` as plain dicts; this edge module only
formats and writes them. Figures use matplotlib's Agg backend (no display needed).
"""

from __future__ import annotations

import json
import math
import platform
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")


def progress(items: Iterable[T], description: str, enabled: bool = True) -> Iterable[T]:
    """A tqdm progress bar on stderr over ``items`` (silent when disabled or not a terminal)."""
    if not enabled:
        return items
    from tqdm import tqdm

    return tqdm(items, desc=description, file=sys.stderr, leave=False, disable=None)


def percent(value: float) -> str:
    return (
        "-"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else f"{100 * value:.1f}"
    )


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A markdown table (readable as plain text too)."""
    cells = [[str(c) for c in row] for row in rows]
    widths = [max(len(str(h)), *(len(r[i]) for r in cells)) for i, h in enumerate(headers)]
    line = "| " + " | ".join(str(h).ljust(w) for h, w in zip(headers, widths, strict=True)) + " |"
    rule = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    body = [
        "| " + " | ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) + " |"
        for row in cells
    ]
    return "\n".join([line, rule, *body])


def confusion_table(labels: Sequence[str], confusion: Sequence[Sequence[int]]) -> str:
    """Rows are the true class, columns the predicted one."""
    headers = ["true \\ predicted", *labels]
    return table(headers, [[label, *row] for label, row in zip(labels, confusion, strict=True)])


def per_class_table(result: dict[str, Any]) -> str:
    rows = [
        [c, result["support"][c], percent(result["precision"][c]), percent(result["recall"][c])]
        for c in result["labels"]
    ]
    return table(["class", "support", "precision %", "recall %"], rows)


def summary_text(name: str, result: dict[str, Any]) -> str:
    """Accuracy +- std, balanced accuracy, per-class table and confusion matrix."""
    lines = [
        f"{name}: {result['n_splits']} split(s)",
        f"accuracy          {percent(result['accuracy_mean'])} +- "
        f"{percent(result['accuracy_std'])} %",
        f"balanced accuracy {percent(result['balanced_accuracy_mean'])} +- "
        f"{percent(result['balanced_accuracy_std'])} %",
        "",
        per_class_table(result),
        "",
        "confusion (summed over splits):",
        confusion_table(result["labels"], result["confusion"]),
    ]
    return "\n".join(lines)


def pyplot():
    """matplotlib's pyplot on the Agg backend (files only, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(figure, path: str | Path, dpi: int = 100) -> Path:
    """Lay out, write (creating the folder) and close a figure; return its path."""
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    pyplot().close(figure)
    return path


def save_confusion_png(
    path: str | Path, labels: Sequence[str], confusion: Sequence[Sequence[int]], title: str
) -> Path:
    """Write the confusion matrix as a PNG heat map with counts in the cells."""
    plt = pyplot()
    matrix = np.asarray(confusion)
    size = max(4.0, 0.7 * len(labels) + 2.0)
    figure, axes = plt.subplots(figsize=(size + 1, size))
    image = axes.imshow(matrix, cmap="Blues")
    axes.set_xticks(range(len(labels)), labels, rotation=45, ha="right")
    axes.set_yticks(range(len(labels)), labels)
    axes.set_xlabel("predicted")
    axes.set_ylabel("true")
    axes.set_title(title)
    threshold = matrix.max() / 2 if matrix.size else 0
    for i in range(matrix.shape[0]):
        for j in range(matrix.shape[1]):
            colour = "white" if matrix[i, j] > threshold else "black"
            axes.text(j, i, str(matrix[i, j]), ha="center", va="center", color=colour)
    figure.colorbar(image, ax=axes)
    return save_figure(figure, path)


def save_separability_png(
    path: str | Path, panels: dict[str, list[dict[str, Any]]], title: str = "Seed figure 2.3"
) -> Path:
    """One panel per dataset: separability against effective dimensionality, every curve."""
    plt = pyplot()
    figure, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.5), squeeze=False)
    styles = {"proposed": "-", "traditional": "--"}
    for axis, (name, curves) in zip(axes[0], panels.items(), strict=True):
        for curve in curves:
            axis.plot(
                curve["dimensions"],
                curve["separability"],
                styles[curve["stacking"]],
                marker="o",
                markersize=3,
                label=f"{curve['method'].upper()} {curve['stacking']}",
            )
        axis.set_title(name)
        axis.set_xlabel("effective dimensionality")
        axis.set_ylabel("separability")
        axis.set_ylim(0, 1.02)
        axis.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=8, loc="lower right")
    figure.suptitle(title)
    return save_figure(figure, path)


def environment() -> dict[str, str]:
    """Versions that a reader needs to rerun the numbers."""
    import sklearn

    versions = {"python": platform.python_version(), "numpy": np.__version__}
    versions["scikit-learn"] = sklearn.__version__
    try:
        import aeon

        versions["aeon"] = aeon.__version__
    except ImportError:  # aeon is optional for `pantomime eval`
        pass
    return versions


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating | float):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(path: str | Path, report: dict[str, Any]) -> Path:
    """Write a report (numpy values converted; NaN/inf become null)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(report), indent=2) + "\n")
    return path
