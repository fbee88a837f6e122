"""``pantomime track train`` (the module the CLI registers): a file that loads, clear errors."""

import argparse

from tracker.thesis import load_model, train_cmd


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    train_cmd.configure(parser)
    return parser.parse_args(list(argv))


def test_train_writes_a_model_the_tracker_loads(msrc12, tmp_path, capsys):
    out = tmp_path / "model.npz"
    code = train_cmd.run(
        _args(
            "--data", str(msrc12), "--out", str(out), "--small", "--subjects", "p03", "--limit", "2"
        )
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "components by BIC" in printed and f"wrote {out}" in printed
    assert load_model(out).info["subjects"] == ["p03"]


def test_train_writes_to_the_default_path(msrc12, tmp_path, monkeypatch):
    monkeypatch.setenv("PANTOMIME_CACHE", str(tmp_path))
    monkeypatch.setenv("PANTOMIME_SHARED_DATA", str(msrc12.parent))
    assert train_cmd.run(_args("--small", "--subjects", "p04", "--limit", "1")) == 0
    assert load_model().info["subjects"] == ["p04"]


def test_train_errors_are_one_line(tmp_path, msrc12, capsys, monkeypatch):
    monkeypatch.delenv("PANTOMIME_SHARED_DATA", raising=False)
    monkeypatch.setattr(train_cmd, "SHARED_BESIDE", tmp_path / "no-shared-data")
    assert train_cmd.run(_args()) == 2
    assert "--data" in capsys.readouterr().err
    assert train_cmd.run(_args("--data", str(tmp_path / "missing"))) == 2
    assert "no such folder" in capsys.readouterr().err
    assert train_cmd.run(_args("--data", str(msrc12), "--subjects", "p99", "--small")) == 2
    err = capsys.readouterr().err
    assert err.startswith("pantomime track train:") and "p99" in err
    assert train_cmd.run(_args("--data", str(msrc12), "--limit", "0")) == 2


def test_train_finds_the_shared_data_beside_the_checkout(tmp_path, monkeypatch):
    """A checkout with ../shared/data beside it needs no --data (issue 17: `pantomime track
    train` asked for MSRC-12 the user had next to them)."""
    monkeypatch.delenv("PANTOMIME_SHARED_DATA", raising=False)
    beside = tmp_path / "shared" / "data" / "MSRC12"
    beside.mkdir(parents=True)
    monkeypatch.setattr(train_cmd, "SHARED_BESIDE", beside)
    assert train_cmd._default_data() == beside
    monkeypatch.setenv("PANTOMIME_SHARED_DATA", str(tmp_path / "elsewhere"))
    assert train_cmd._default_data() == tmp_path / "elsewhere" / "MSRC12"
