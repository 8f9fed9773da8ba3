"""Headless video: EGL rendering, MP4 and GIF files that decode, frames that change, the simulation untouched."""

from __future__ import annotations

import subprocess
import sys

import av
import numpy as np
import pytest
from PIL import Image

from hyq_mj import Simulator
from hyq_mj.render import VideoRecorder, force_colour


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
    recorded = _drive(sim, recorder)
    path = recorder.save(tmp_path / "clip.mp4", width=320, height=240)
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        frames = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    assert len(frames) == 15  # 0.5 s at 30 fps, the first at t = 1 ms
    assert frames[0].shape == (240, 320, 3)
    assert frames[0].mean() > 5  # not a black image
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 0.5  # the leg moved
    # rendering did not change the simulation
    np.testing.assert_array_equal(recorded, _drive(Simulator(), None))


def test_gif_fallback_and_no_overwrite(tmp_path):
    sim = Simulator()
    recorder = VideoRecorder(sim, fps=60)
    _drive(sim, recorder, steps=100)
    path = recorder.save(tmp_path / "clip.gif", width=160, height=120)
    with Image.open(path) as gif:
        assert gif.n_frames == 6
    with pytest.raises(ValueError, match="exists; nothing is overwritten"):
        recorder.save(path)
    with pytest.raises(ValueError, match="must end in .mp4 or .gif"):
        recorder.save(tmp_path / "clip.avi")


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
