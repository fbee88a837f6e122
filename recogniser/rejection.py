"""The learnt rejection of non-mimes: how likely a window led by a behaviour is a mime of it.

Model
-----
One gradient-boosted ensemble of regression trees (depth 4 by default) per behaviour ``c``,
on the window features of :mod:`recogniser.window_features`, fitted for the log-loss
(scikit-learn's ``HistGradientBoostingClassifier``: histogram-binned splits, so fitting on a
library takes minutes, not tens of minutes):
``P(mime | x, leader c) = sigmoid(b_c + sum_t f_ct(x))``, ``b_c`` the baseline log-odds and
``f_ct`` the (already shrunk) value of the leaf tree ``t`` sends ``x`` to. It is fitted on
windows the stream classified, led by ``c``: positives are windows inside the stroke of a
mime of ``c`` (mimes made from the library's flights: :mod:`evaluation.flight_mimes`);
negatives are windows of real and generated everyday motion, and of mimes of other
behaviours that ``c`` led. Which data, and the command that fits it:
``docs/method-choices.md``, ``python -m evaluation.fit_rejection``. The stream keeps a
window only if this probability reaches the threshold chosen with the trees on the operating
curve of the tuning data (:attr:`MimeRejection.threshold`).

Why trees, not a logistic regression: the rejection must be strict where everyday motion is
common and lenient where mimes are (a still hand near the head is a scratch, in front of the
chest a hover; an arc of 0.6 turns is a swing, of 0.9 a circle): interactions of features,
which a linear model on the same features cannot express without hand-made products. Why
depth 4 and 300 rounds, not depth 3 and 100: on the tuning data the deeper ensemble
commanded about 20 more of 200 generated mimes at the same false-command rate
(``docs/method-choices.md``).

The trees are stored as arrays in a complete binary layout of depth ``D`` (internal nodes
``0..2^D - 2``, children of ``i`` at ``2i + 1`` (``<=`` threshold) and ``2i + 2``; leaves
after them), an early leaf padded with ``+inf`` thresholds, so evaluating every tree of a
batch is ``D`` numpy steps, and gives the fitted model's probabilities exactly (a test
pins it).

The fitted model is **data**, not source: ``recogniser/data/rejection.json``, written by the
fitting command, never by hand, and read at the edges (:mod:`contract.fitted`; the core does
no I/O). :meth:`MimeRejection.as_dict` is its content: the format version, the feature names
it was fitted on, the threshold chosen for it, the command that wrote it, a summary of the
fit, and a few *probes* (windows' features and the probabilities the fit gave them) that
:meth:`MimeRejection.from_dict` checks, so a file that does not reproduce its own fit is
refused. A file fitted on other features than the code computes is refused with an error that
names the command to refit (never a silent "no rejection"). The service needs none of the
data it was learnt from. A behaviour that the model has no trees for (a library may add one)
is never rejected here: probability 1 (the service never flies a behaviour it does not know,
``service.safety``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .window_features import FEATURES

DEPTH = 4
"""Depth of the fitted trees (a deeper ensemble separated the flight-mimes from everyday
motion better than depth 3 at the same false-command rate: ``docs/method-choices.md``)."""
FORMAT = 2
"""Version of the parameters file's layout (:meth:`MimeRejection.as_dict`)."""
REFIT = "python -m evaluation.fit_rejection --write"


@dataclass(frozen=True)
class Trees:
    """One behaviour's ensemble of depth-``D`` trees: ``feature``/``threshold``
    ``(T, 2^D - 1)``, ``leaf`` ``(T, 2^D)`` values and the ``baseline`` log-odds (module
    docstring)."""

    feature: np.ndarray
    threshold: np.ndarray
    leaf: np.ndarray
    baseline: float = 0.0

    def __post_init__(self) -> None:
        feature = np.asarray(self.feature, dtype=np.intp)
        threshold = np.asarray(self.threshold, dtype=float)
        leaf = np.asarray(self.leaf, dtype=float)
        n = feature.shape[0] if feature.ndim == 2 else -1
        internal = feature.shape[1] if feature.ndim == 2 else 0
        depth = int(np.log2(internal + 1)) if internal else 0
        if depth < 1 or 2**depth - 1 != internal or threshold.shape != (n, internal):
            raise ValueError("trees need 2^D - 1 features and thresholds each, D >= 1")
        if leaf.shape != (n, internal + 1) or not np.isfinite(leaf).all():
            raise ValueError(f"trees need {internal + 1} finite leaf values each")
        if ((feature < 0) | (feature >= len(FEATURES))).any() or np.isnan(threshold).any():
            raise ValueError("tree splits must name a window feature and a threshold")
        if not np.isfinite(self.baseline):
            raise ValueError(f"the baseline must be finite, got {self.baseline}")
        object.__setattr__(self, "feature", feature)
        object.__setattr__(self, "threshold", threshold)
        object.__setattr__(self, "leaf", leaf)

    @property
    def depth(self) -> int:
        return int(np.log2(self.feature.shape[1] + 1))

    def raw(self, features: np.ndarray) -> np.ndarray:
        """``b + sum_t f_t(x)`` for features ``(n, F)``."""
        x = np.asarray(features, dtype=float)
        trees = np.arange(self.feature.shape[0])
        node = np.zeros((x.shape[0], trees.size), dtype=np.intp)
        for _ in range(self.depth):
            split = self.feature[trees, node]
            right = np.take_along_axis(x, split, axis=1) > self.threshold[trees, node]
            node = 2 * node + 1 + right
        return self.baseline + self.leaf[trees, node - self.feature.shape[1]].sum(axis=1)


@dataclass(frozen=True)
class MimeRejection:
    """Per-behaviour boosted trees on window features.

    Attributes
    ----------
    features : tuple of str
        The feature names the trees split on (must be :data:`FEATURES`).
    trees : mapping of str to Trees
        One ensemble per behaviour.
    """

    features: tuple[str, ...]
    trees: Mapping[str, Trees]
    threshold: float = 0.5
    """The rejection threshold chosen for these trees on the tuning data."""
    command: str = ""
    """The command that fitted them."""
    summary: Mapping = field(default_factory=dict)
    """What the fit saw and chose (windows per group, the chosen point of the curve)."""

    def __post_init__(self) -> None:
        if tuple(self.features) != FEATURES:
            missing = sorted(set(FEATURES) - set(self.features))
            extra = sorted(set(self.features) - set(FEATURES))
            raise ValueError(
                "the rejection model was fitted on other window features than "
                f"recogniser.window_features computes (missing {missing}, extra {extra}, or "
                f"another order); refit it: {REFIT}"
            )
        if not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"the rejection threshold must be in [0, 1], got {self.threshold}")

    @property
    def behaviours(self) -> tuple[str, ...]:
        return tuple(self.trees)

    def probabilities(self, features: np.ndarray, behaviour: str) -> np.ndarray:
        """``P(mime)`` of windows ``(n, F)`` all led by ``behaviour``."""
        features = np.atleast_2d(np.asarray(features, float))
        if behaviour not in self.trees:
            return np.ones(features.shape[0])
        raw = self.trees[behaviour].raw(features)
        return 1.0 / (1.0 + np.exp(-np.clip(raw, -50.0, 50.0)))

    def probability(self, features: np.ndarray, behaviour: str) -> float:
        """``P(mime)`` of one window's features ``(F,)`` led by ``behaviour``."""
        return float(self.probabilities(features, behaviour)[0])

    def as_dict(self, probes: np.ndarray | None = None, probe_leaders=()) -> dict:
        """The parameters file's content; ``probes`` (windows' features) and their leaders
        are stored with the probabilities these trees give them, for :func:`load` to check."""
        checks = []
        if probes is not None:
            for features, leader in zip(np.atleast_2d(probes), probe_leaders, strict=True):
                checks.append(
                    {
                        "behaviour": str(leader),
                        "features": [_short(float(v)) for v in features],
                        "probability": self.probability(features, str(leader)),
                    }
                )
        return {
            "format": FORMAT,
            "command": self.command,
            "threshold": self.threshold,
            "summary": dict(self.summary),
            "probes": checks,
            "features": list(self.features),
            "behaviours": {
                b: {
                    "baseline": t.baseline,
                    "feature": t.feature.tolist(),
                    "threshold": [[_short(v) for v in row] for row in t.threshold],
                    "leaf": [[_short(v) for v in row] for row in t.leaf],
                }
                for b, t in self.trees.items()
            },
        }

    @classmethod
    def from_dict(cls, parameters: Mapping) -> MimeRejection:
        if parameters.get("format") != FORMAT:
            raise ValueError(
                f"rejection parameters of format {parameters.get('format')!r}, this code reads "
                f"format {FORMAT}; refit them: {REFIT}"
            )
        trees = {
            b: Trees(
                np.array(p["feature"]),
                np.array([[np.inf if v is None else v for v in r] for r in p["threshold"]], float),
                np.array(p["leaf"], float),
                float(p["baseline"]),
            )
            for b, p in parameters["behaviours"].items()
        }
        rejection = cls(
            tuple(parameters["features"]),
            trees,
            float(parameters["threshold"]),
            str(parameters.get("command", "")),
            dict(parameters.get("summary", {})),
        )
        for probe in parameters.get("probes", ()):
            got = rejection.probability(np.array(probe["features"]), probe["behaviour"])
            if abs(got - probe["probability"]) > 1e-6:
                behaviour, fitted = probe["behaviour"], probe["probability"]
                raise ValueError(
                    "the rejection parameters do not reproduce their own fit (a "
                    f"{behaviour} probe gives {got:.6f}, the fit gave {fitted:.6f}); "
                    f"refit: {REFIT}"
                )
        return rejection

    @classmethod
    def fit(
        cls,
        features: np.ndarray,
        behaviours: Sequence[str],
        is_mime: np.ndarray,
        weights: np.ndarray | None = None,
        n_trees: int = 300,
        eta: float = 0.1,
        depth: int = DEPTH,
    ) -> MimeRejection:
        """Fit one boosted ensemble per leading behaviour (scikit-learn) and keep its trees.

        Parameters
        ----------
        features : array (n, F)
        behaviours : sequence of str
            Each window's leading behaviour.
        is_mime : array (n,) of bool
        weights : array (n,), optional
            Per-window sample weights.
        n_trees, eta, depth : int, float, int
            Boosting rounds, learning rate and the trees' depth. The fit is deterministic
            (no early stopping, no subsampling).
        """
        from sklearn.ensemble import HistGradientBoostingClassifier

        features = np.asarray(features, float)
        leaders = np.asarray(behaviours)
        target = np.asarray(is_mime, bool)
        weights = np.ones(len(target)) if weights is None else np.asarray(weights, float)
        trees = {}
        for behaviour in sorted(set(leaders.tolist())):
            rows = leaders == behaviour
            if len(set(target[rows].tolist())) < 2:
                raise ValueError(f"{behaviour}: need windows of both mimes and non-mimes to fit")
            model = HistGradientBoostingClassifier(
                max_iter=n_trees,
                learning_rate=eta,
                max_depth=depth,
                max_leaf_nodes=None,
                early_stopping=False,
                random_state=0,
            )
            model.fit(features[rows], target[rows], sample_weight=weights[rows])
            trees[behaviour] = _export(model, depth)
        return cls(FEATURES, trees)

    def with_threshold(self, threshold: float, command: str = "", summary=None) -> MimeRejection:
        """The same trees with the threshold chosen for them and how they were fitted."""
        return MimeRejection(
            self.features, self.trees, threshold, command, dict(summary or self.summary)
        )


def _export(model, depth: int) -> Trees:
    """The fitted trees of a binary HistGradientBoostingClassifier, in the complete layout of
    depth ``depth`` of the module docstring."""
    internal = 2**depth - 1
    features, thresholds, leaves = [], [], []
    for (predictor,) in model._predictors:
        feature = np.zeros(internal, dtype=np.intp)
        threshold = np.full(internal, np.inf)
        leaf = np.zeros(internal + 1)
        _place(predictor.nodes, feature, threshold, leaf, 0, 0, 0, depth)
        features.append(feature)
        thresholds.append(threshold)
        leaves.append(leaf)
    baseline = float(np.ravel(model._baseline_prediction)[0])
    return Trees(np.array(features), np.array(thresholds), np.array(leaves), baseline)


def _place(nodes, feature, threshold, leaf, node: int, slot: int, depth: int, full: int) -> None:
    """Copy the predictor's ``node`` and its subtree into the complete layout of depth
    ``full`` at ``slot`` (``depth`` deep)."""
    internal = len(feature)
    here = nodes[node]
    if here["is_leaf"]:  # every path below this slot ends here
        first = slot
        for _ in range(full - depth):
            first = 2 * first + 1
        leaf[first - internal : first - internal + 2 ** (full - depth)] = here["value"]
        return
    feature[slot] = here["feature_idx"]
    threshold[slot] = here["num_threshold"]
    _place(nodes, feature, threshold, leaf, int(here["left"]), 2 * slot + 1, depth + 1, full)
    _place(nodes, feature, threshold, leaf, int(here["right"]), 2 * slot + 2, depth + 1, full)


def _short(value: float) -> float | None:
    """A float as kept in the parameters file: exactly (``repr`` round-trips a float64: a
    split threshold rounded could send a feature equal to it the other way); +inf (a padded
    split that sends everything left) as null, which JSON can hold."""
    return None if value == np.inf else float(value)
