"""Issue 2's headline numbers: 5-fold x 10 accuracy of proposed-PCA + KNN (k = 9, d = 6) on
the synthetic quadrotor set, with and without Bayesian bias compensation, beside the seed's
97.1 +- 1.2 %; and the bias-compensation effect on data with one class spread wider.

Run: ``python -m bench.accuracy_bench``.
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics import balanced_accuracy_score, recall_score
from sklearn.model_selection import RepeatedStratifiedKFold, cross_val_score

from recogniser.classifier import BiasCompensatedKNN
from recogniser.pipeline import RecogniserConfig, make_classifier, prepare_flights
from recogniser.synthetic_flights import synthetic_behaviours

COMMAND = "python -m bench.accuracy_bench"


def _wide_class(rng, n):
    centres = [(5.0, 0.0), (-5.0, 0.0), (0.0, 5.0), (0.0, -5.0)]
    X = np.vstack(
        [rng.normal((0.0, 0.0), 3.0, (n, 2))] + [rng.normal(c, 0.3, (n, 2)) for c in centres]
    )
    return X, np.repeat(np.arange(5), n)


def measure(quick: bool = False) -> list[dict]:
    library = synthetic_behaviours(100, random_state=0)
    labels = np.array([t.label for t in library])
    rows = []
    for compensate in (False, True):
        config = RecogniserConfig(compensate=compensate)
        X = prepare_flights(library, config)
        cv = RepeatedStratifiedKFold(n_splits=5, n_repeats=2 if quick else 10, random_state=0)
        scores = cross_val_score(make_classifier(config), X, labels, cv=cv) * 100
        name = "with" if compensate else "without"
        rows.append(
            {
                "quantity": (
                    "quadrotor 5-fold x 10, proposed PCA + KNN (k=9, d=6), "
                    f"{name} bias compensation (seed: 97.1 +- 1.2)"
                ),
                "value": f"{scores.mean():.2f} +- {scores.std():.2f}",
                "unit": "%",
                "command": COMMAND,
            }
        )
    plain, compensated, wide_plain, wide_comp = [], [], [], []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        X, y = _wide_class(rng, 30)
        X_test, y_test = _wide_class(rng, 1000)
        for flag, scores, wide in ((False, plain, wide_plain), (True, compensated, wide_comp)):
            predicted = BiasCompensatedKNN(9, compensate=flag).fit(X, y).predict(X_test)
            scores.append(balanced_accuracy_score(y_test, predicted) * 100)
            wide.append(recall_score(y_test, predicted, average=None)[0] * 100)
    rows.append(
        {
            "quantity": (
                "balanced accuracy, one class spread 10x wider (10 seeds): plain -> compensated"
            ),
            "value": f"{np.mean(plain):.1f} -> {np.mean(compensated):.1f}",
            "unit": "%",
            "command": COMMAND,
        }
    )
    rows.append(
        {
            "quantity": "recall of the wide class: plain -> compensated",
            "value": f"{np.mean(wide_plain):.1f} -> {np.mean(wide_comp):.1f}",
            "unit": "%",
            "command": COMMAND,
        }
    )
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
