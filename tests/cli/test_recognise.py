"""``pantomime recognise`` and the interim ``pantomime demo``, through the real entry point."""

from cli.main import main
from contract.recording import save_recordings
from tracker.scripted_mime import scripted_session


def test_recognise_prints_the_behaviours_of_a_recorded_session(tmp_path, capsys):
    track, _segments = scripted_session(("take_off", "circle"), random_state=2)
    folder = save_recordings(tmp_path / "session", [track])
    assert main(["recognise", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "behaviours: take_off, circle" in out
    assert "p=" in out


def test_recognise_reports_a_bad_file_without_a_traceback(tmp_path, capsys):
    bad = tmp_path / "broken.csv"
    bad.write_text("time,hand_left_x,hand_left_y,hand_left_z\n0.0,1,2\n")
    assert main(["recognise", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "broken.csv" in err and "Traceback" not in err


def test_demo_rejects_an_unknown_mime(capsys):
    assert main(["demo", "--mimes", "take_off,backflip"]) == 2
    assert "backflip" in capsys.readouterr().out
