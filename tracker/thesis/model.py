"""The trained pose model: what ``pantomime track train`` writes and the tracker loads.

A :class:`PoseModel` is the model camera (intrinsics and depth unit, :mod:`.layout`), the
PCA subspace (:mod:`.mixture`) and the OU mixture in it (:mod:`.ou`), plus a record of how
it was trained (``info``: subjects, settings, BIC table, sample counts, seconds).

File
----
One ``.npz`` (numpy's zip of arrays, read without pickle) holding :data:`FORMAT` and
:data:`VERSION`; any other file, or another version, is refused by :func:`load_model`
with a :class:`ModelFileError` that says how to rebuild it. The default place is
:func:`default_model_path` (``$PANTOMIME_CACHE``, else ``$XDG_CACHE_HOME/pantomime``, else
``~/.cache/pantomime``), so a tracker finds the model that ``train`` built.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tracker.body import CameraIntrinsics

from .mixture import Subspace
from .ou import OUMixture

FORMAT = "pantomime.thesis-pose-model"
VERSION = 1
MODEL_FILENAME = f"thesis-pose-model-v{VERSION}.npz"
_REBUILD = "build one with `pantomime track train` (or tracker.thesis.train_model)"


class ModelFileError(ValueError):
    """A pose model file that cannot be used, with what to do about it."""


@dataclass(frozen=True, eq=False)
class PoseModel:
    """Everything the thesis pose estimator needs (module docstring)."""

    intrinsics: CameraIntrinsics
    depth_scale: float
    subspace: Subspace
    motion: OUMixture
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        s, m = self.subspace, self.motion
        D, d, K = s.mean.shape[0], s.dim, m.n_components
        shapes = {
            "subspace basis": (s.basis.shape, (D, d)),
            "subspace residual": (s.residual.shape, (D, D)),
            "means": (m.means.shape, (K, d)),
            "covariances": (m.covariances.shape, (K, d, d)),
            "rates": (m.rates.shape, (K,)),
        }
        for name, (shape, expected) in shapes.items():
            if shape != expected:
                raise ModelFileError(f"{name} has shape {shape}, expected {expected}")
        if not np.isclose(m.weights.sum(), 1.0) or (m.weights < 0).any():
            raise ModelFileError("mixture weights must be non-negative and sum to one")
        if not (np.abs(m.rates) < 1).all() or not 0 <= m.stay < 1:
            raise ModelFileError("OU rates must lie in (-1, 1) and stay in [0, 1)")
        if not (self.depth_scale > 0):
            raise ModelFileError(f"depth_scale must be positive, got {self.depth_scale}")


def default_model_path() -> Path:
    """Where ``train`` writes and the tracker looks by default (module docstring)."""
    root = os.environ.get("PANTOMIME_CACHE")
    if root:
        return Path(root) / MODEL_FILENAME
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "pantomime" / MODEL_FILENAME


def save_model(model: PoseModel, path: str | Path) -> Path:
    """Write ``model`` to ``path`` (``.npz`` appended if missing), creating its folder."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    i, s, m = model.intrinsics, model.subspace, model.motion
    arrays = {
        "format": np.array(FORMAT),
        "version": np.array(VERSION),
        "intrinsics": np.array([i.fx, i.fy, i.cx, i.cy, i.width, i.height], float),
        "depth_scale": np.array(model.depth_scale),
        "subspace_mean": s.mean,
        "subspace_basis": s.basis,
        "subspace_variances": s.variances,
        "subspace_residual": s.residual,
        "weights": m.weights,
        "means": m.means,
        "covariances": m.covariances,
        "rates": m.rates,
        "stay": np.array(m.stay),
        "frame_period": np.array(m.frame_period),
        "info": np.array(json.dumps(model.info, default=str)),
    }
    temporary = path.with_name(path.name + ".part.npz")
    np.savez(temporary, **arrays)  # type: ignore[arg-type]  # written aside, then moved: a reader never sees half a file
    temporary.replace(path)
    return path


def load_model(path: str | Path | None = None) -> PoseModel:
    """Read a model written by :func:`save_model` (default: :func:`default_model_path`).

    Raises
    ------
    ModelFileError
        No file there, not a pose model, another format version, or inconsistent arrays.
    """
    path = Path(path) if path is not None else default_model_path()
    if not path.is_file():
        raise ModelFileError(f"{path}: no pose model there; {_REBUILD}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as error:
        raise ModelFileError(f"{path}: not a pose model file ({error}); {_REBUILD}") from None
    if "format" not in arrays or str(arrays["format"]) != FORMAT:
        raise ModelFileError(f"{path}: not a pantomime thesis pose model; {_REBUILD}")
    version = int(arrays.get("version", -1))
    if version != VERSION:
        raise ModelFileError(
            f"{path}: pose model format version {version}, this pantomime reads version "
            f"{VERSION}; {_REBUILD}"
        )
    try:
        fx, fy, cx, cy, width, height = (float(v) for v in arrays["intrinsics"])
        return PoseModel(
            intrinsics=CameraIntrinsics(fx, fy, cx, cy, int(width), int(height)),
            depth_scale=float(arrays["depth_scale"]),
            subspace=Subspace(
                arrays["subspace_mean"],
                arrays["subspace_basis"],
                arrays["subspace_variances"],
                arrays["subspace_residual"],
            ),
            motion=OUMixture(
                arrays["weights"],
                arrays["means"],
                arrays["covariances"],
                arrays["rates"],
                float(arrays["stay"]),
                float(arrays["frame_period"]),
            ),
            info=json.loads(str(arrays["info"])),
        )
    except (KeyError, ValueError, TypeError) as error:
        raise ModelFileError(f"{path}: damaged pose model ({error}); {_REBUILD}") from None
