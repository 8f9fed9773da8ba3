"""``python -m hyq_mj.run``: every option checked before any work, no half-written or empty folder, Ctrl-C."""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from hyq_mj import run
from hyq_mj.figures import video as render


def _clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    env.update(extra)
    return env


@pytest.mark.parametrize("options, named", [
    (["--video", "{tmp}/walk.gif", "--fps", "60"], "--video {tmp}/walk.gif with --fps 60"),
    (["--video", "{tmp}/walk.avi"], "--video {tmp}/walk.avi: the name must end in .mp4 or .gif"),
    (["--video", "{tmp}/no/walk.mp4"], "--video {tmp}/no/walk.mp4: the folder {tmp}/no does not exist"),
    (["--video", "{tmp}/taken.mp4"], "--video {tmp}/taken.mp4: exists"),
    (["--gains", "{tmp}/none.json"], "--gains {tmp}/none.json: no such file"),
])
def test_every_option_is_checked_before_any_work(tmp_path, capsys, options, named):
    (tmp_path / "taken.mp4").write_bytes(b"")
    out = tmp_path / "out"
    code = run.main([o.format(tmp=tmp_path) for o in options] + ["--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("error: " + named.format(tmp=tmp_path)) and err.count("\n") == 1  # one line
    assert "simulating" not in err  # nothing ran
    assert not out.exists()  # and no folder was made


def test_a_renderer_that_cannot_start_fails_before_any_folder(tmp_path):
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "hyq_mj.run", "--out", str(out), "--video", str(tmp_path / "w.mp4")],
                          capture_output=True, text=True, timeout=120, env=_clean_env(MUJOCO_GL="glfw"))
    assert done.returncode == 2
    assert done.stderr.startswith("error: cannot render a video with MUJOCO_GL=glfw") and done.stderr.count("\n") == 1
    assert "Traceback" not in done.stderr and "simulating" not in done.stderr
    assert not out.exists() and not (tmp_path / "w.mp4").exists()


def _interrupt(*args: object, **kwargs: object) -> None:
    raise KeyboardInterrupt


def test_ctrl_c_during_the_simulations_removes_the_empty_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(run, "walking", _interrupt)
    assert run.main(["--quiet"]) == 130
    err = capsys.readouterr().err
    assert err.startswith("interrupted during the simulations: nothing was written (removed the empty runs/")
    assert not (tmp_path / "runs").exists()  # runs/<timestamp>/ and the runs/ it made are gone


def test_ctrl_c_never_removes_a_folder_that_was_there(tmp_path, capsys, monkeypatch):
    mine = tmp_path / "mine"
    mine.mkdir()
    monkeypatch.setattr(run, "walking", _interrupt)
    assert run.main(["--quiet", "--out", str(mine)]) == 130
    assert "was there before and is kept" in capsys.readouterr().err
    assert mine.is_dir()


def test_ctrl_c_during_the_video_keeps_the_results_and_drops_the_unfinished_video(tmp_path, capsys, monkeypatch):
    video = tmp_path / "walk.mp4"

    def half_written(frames: object, path: pathlib.Path, fps: int) -> pathlib.Path:
        pathlib.Path(path).write_bytes(b"half a video")
        raise KeyboardInterrupt

    monkeypatch.setattr(render, "write_video", half_written)
    out = tmp_path / "out"
    assert run.main(["--quiet", "--cycles", "1", "--controller", "pid", "--out", str(out), "--video", str(video)]) == 130
    err = capsys.readouterr().err
    assert f"interrupted while rendering {video}: kept {out}/ with fig5_walking_cycle.png" in err
    assert f"removed the unfinished {video}" in err
    assert (out / "metrics.json").exists() and not video.exists()


def test_ctrl_c_stops_a_real_run_cleanly(tmp_path):
    out = tmp_path / "out"
    # a run started from a background job inherits SIGINT ignored, and Python then installs no KeyboardInterrupt:
    # the child gets the default disposition a user's terminal gives it
    child = subprocess.Popen([sys.executable, "-m", "hyq_mj.run", "--cycles", "40", "--out", str(out), "--quiet"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_clean_env(),
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while not out.exists() and time.monotonic() < deadline and child.poll() is None:
            time.sleep(0.05)  # the folder is made right before the simulations start
        time.sleep(0.5)
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    finally:
        child.kill()
    assert child.returncode == 130, err
    assert err.startswith("interrupted during the simulations") and "Traceback" not in err
    assert not out.exists()


def test_help_fits_both_scenes():
    text = run.parser().format_help()
    assert "fixed to the table" not in text
    assert "table" in text and "slider" in text
