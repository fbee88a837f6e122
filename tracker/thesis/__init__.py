"""The thesis's pose model: a mixture of Ornstein-Uhlenbeck processes tracked by a
Rao-Blackwellised particle filter, from head, neck and hand pixels to a 3D upper body.

numpy/scipy/scikit-learn only; no image code (that is :mod:`tracker.camera`) and no I/O
but the model file (:mod:`.model`) and reading MSRC-12 for training (:mod:`.split`).

Modules, in the order the data flows:

* :mod:`.split` - the fixed MSRC-12 subject split (train p01-p15, test p16-p30);
* :mod:`.priors` - person frame, retargeting, Poisson disk coverage, virtual cameras;
* :mod:`.projection` - ``P = K [R | t]``, projection and reprojection with depth;
* :mod:`.layout` - the per-arm state vector and what is measured;
* :mod:`.mixture` - the PCA subspace and the GMM chosen by BIC;
* :mod:`.ou` - the OU mixture, its ML rates (a cubic) and sticky switching;
* :mod:`.resampling`, :mod:`.mkf` - the mixture Kalman filter;
* :mod:`.training`, :mod:`.model` - building, saving and loading a :class:`PoseModel`;
* :mod:`.estimator` - :class:`ThesisPoseEstimator`: ``step(BodyMeasurement) -> BodyPose``,
  and :func:`make_estimator` (what ``pantomime track --backend thesis`` calls);
* :mod:`.baselines` - the constant-velocity Kalman and the GMM-without-dynamics peers;
* :mod:`.simulate` - head, neck and hand measurements from true skeletons (benchmark, tests).
"""

from .estimator import DEFAULT_PARTICLES, PoseEstimator, ThesisPoseEstimator, make_estimator
from .model import (
    ModelFileError,
    PoseModel,
    default_model_path,
    load_model,
    save_model,
)
from .split import TEST_SUBJECTS, TRAIN_SUBJECTS
from .training import TrainingConfig, train_model

__all__ = [
    "DEFAULT_PARTICLES",
    "TEST_SUBJECTS",
    "TRAIN_SUBJECTS",
    "ModelFileError",
    "PoseEstimator",
    "PoseModel",
    "ThesisPoseEstimator",
    "TrainingConfig",
    "default_model_path",
    "load_model",
    "make_estimator",
    "save_model",
    "train_model",
]
