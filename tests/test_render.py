"""Headless video: EGL rendering, MP4 and GIF files that decode, frames that change, the simulation untouched."""

from __future__ import annotations

import subprocess
import sys

import av
import numpy as np
import pytest
from PIL import Image

from hyq_mj import Simulator
from hyq_mj.render import Painter, VideoRecorder, force_colour, write_video


def _drive(sim: Simulator, recorder: VideoRecorder | None, steps: int = 500) -> np.ndarray:
    trace = []
    for k in range(steps):
        sim.step([0.35 * np.sin(8e-3 * k), -0.35 * np.sin(6e-3 * k)])
        if recorder is not None:
            recorder.capture()
        trace.append(sim.q)
    return np.array(trace)


def test_mp4_clip_decodes_with_the_right_frames(tmp_path):
    sim = Simulator()
    recorder = VideoRecorder(sim, fps=30)
    _drive(sim, recorder)
    path = recorder.save(tmp_path / "clip.mp4", width=320, height=240)
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        frames = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    assert len(frames) == 15  # 0.5 s at 30 fps, the first at t = 1 ms
    assert frames[0].shape == (240, 320, 3)
    assert frames[0].mean() > 5  # not a black image
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 0.5  # the leg moved


def test_rendering_while_running_does_not_change_the_simulation():
    sim = Simulator()
    painter = Painter("fixed", width=160, height=120)
    trace = []
    for k in range(300):
        sim.step([0.35 * np.sin(8e-3 * k), -0.35 * np.sin(6e-3 * k)])
        if k % 10 == 0:
            painter.frame(sim.data.qpos, sim.hydraulic_force, sim.time)
        trace.append(np.concatenate([sim.data.qpos, sim.data.qvel, sim.pressures.ravel()]))
    painter.close()
    plain = Simulator()
    again = []
    for k in range(300):
        plain.step([0.35 * np.sin(8e-3 * k), -0.35 * np.sin(6e-3 * k)])
        again.append(np.concatenate([plain.data.qpos, plain.data.qvel, plain.pressures.ravel()]))
    np.testing.assert_array_equal(np.array(trace), np.array(again))


def test_gif_and_no_overwrite(tmp_path):
    sim = Simulator()
    recorder = VideoRecorder(sim, fps=30)
    _drive(sim, recorder, steps=100)
    path = recorder.save(tmp_path / "clip.gif", width=160, height=120)
    with Image.open(path) as gif:
        assert gif.n_frames == 3
        assert gif.info["duration"] in (30, 40)  # ms, in GIF's 10 ms units
    with pytest.raises(ValueError, match="exists; nothing is overwritten"):
        recorder.save(path)
    with pytest.raises(ValueError, match="must end in .mp4 or .gif"):
        recorder.save(tmp_path / "clip.avi")
    with pytest.raises(ValueError, match="30 fps"):
        write_video(iter([np.zeros((16, 16, 3), np.uint8)]), tmp_path / "fast.gif", 60)
    with pytest.raises(ValueError, match="fps must be 30 or 60"):
        VideoRecorder(sim, fps=30.0)


def test_mp4_falls_back_to_gif_without_pyav(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "av", None)  # import av now raises ImportError
    frames = [np.full((32, 32, 3), v, np.uint8) for v in (0, 128, 255)]
    written = write_video(iter(frames), tmp_path / "clip.mp4", 30)
    assert written == tmp_path / "clip.gif" and written.exists()
    assert not (tmp_path / "clip.mp4").exists()


def test_a_reset_simulator_needs_a_new_recorder():
    sim = Simulator()
    recorder = VideoRecorder(sim)
    sim.step([0.0, 0.0])
    recorder.capture()
    sim.reset()
    sim.step([0.0, 0.0])
    with pytest.raises(ValueError, match="new VideoRecorder"):
        recorder.capture()


def test_force_colours():
    assert force_colour(3216.0)[0] > 0.8 and force_colour(-3216.0)[2] > 0.8
    np.testing.assert_allclose(force_colour(0.0)[:3], [0.6, 0.6, 0.62])


def test_run_writes_a_playable_video(tmp_path):
    video = tmp_path / "walk.mp4"
    done = subprocess.run([sys.executable, "-m", "hyq_mj.run", "--out", str(tmp_path / "run"), "--cycles", "1",
                           "--controller", "pid", "--video", str(video), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    with av.open(str(video)) as container:
        count = sum(1 for _ in container.decode(video=0))
    assert count == 60  # 2 s at 30 fps
