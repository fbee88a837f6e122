"""`pantomime reproduce` in its quick mode through the real CLI entry."""

from __future__ import annotations

import json

import numpy as np

from cli.main import main
from evaluation.datasets import resample_cases
from evaluation.seed_tables import SEED


def test_quick_reproduce_quadrotor_table(capsys, tmp_path):
    code = main(["reproduce", "--quick", "--out", str(tmp_path), "--no-progress"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "Table 2.4" in out and "DTW" in out and "Proposed PCA KNN" in out
    # The tables whose data is not offline say so.
    assert "Table 2.1" not in out  # quick mode runs table 2.4 only
    report = json.loads((tmp_path / "reproduce.json").read_text())
    table = report["tables"]["quadrotor"]
    assert table["n_cases"] == 5 * 40 and "x 2" in table["protocol"]
    rows = {r["row"]: r for r in table["rows"]}
    assert set(SEED["quadrotor"]) <= set(rows)
    assert rows["Proposed PCA KNN"]["k"] is not None and rows["Proposed PCA KNN"]["d"] % 3 == 0
    assert rows["Proposed PCA KNN"]["seed"] == 97.1
    assert rows["Proposed PCA KNN"]["accuracy"] > 80.0
    png = tmp_path / "figure_2_3.png"
    assert png.stat().st_size > 1000
    curves = report["figure_2_3"]["curves"]["quadrotor"]
    assert {c["method"] for c in curves} == {"pca", "svd", "nmf", "cv"}


def test_unavailable_tables_are_named_and_unknown_tables_refused(capsys, tmp_path):
    code = main(["reproduce", "--tables", "2.1,2.2", "--out", str(tmp_path), "--no-progress"])
    out, _ = capsys.readouterr()
    assert code == 0
    assert "not available offline" in out and "--auslan PATH" in out and "--characters PATH" in out
    code = main(["reproduce", "--tables", "3.1", "--out", str(tmp_path)])
    _, err = capsys.readouterr()
    assert code == 2 and err.startswith("pantomime reproduce: unknown table")


def test_resample_cases_to_fixed_length():
    cases = [np.arange(14.0).reshape(2, 7), np.ones((2, 29))]
    X = resample_cases(cases, 20)
    assert X.shape == (2, 2, 20)
    assert X[0, 0, 0] == 0.0 and X[0, 0, -1] == 6.0
