"""Headless video of the leg: MuJoCo's renderer through EGL when there is no display, the cylinders coloured by their
force, the simulated time on every frame; MP4 (H.264, encoded by PyAV's own FFmpeg) or GIF (Pillow).

Rendering never changes the simulation: frames are drawn from a copy of the model (whose colours change) and a
separate ``MjData`` that receives only the positions. The scenes' ``side`` camera frames the leg; on the slider it
follows the carriage.
"""

from __future__ import annotations

import os
import pathlib
import re
import warnings
from typing import Iterable, Iterator

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from hyq_mj.leg import scenes as leg_model
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator
from hyq_mj.hydraulics.params import HydraulicParams

FORMATS = (".mp4", ".gif")
RATES = (30, 60)  # frames per second


def force_colour(force: float, full_force: float = HydraulicParams().full_force(0)) -> np.ndarray:
    """RGBA for a cylinder force in N: red extending, blue retracting, grey at zero, saturated at ±``full_force``
    (N, the cylinder's largest force: ``HydraulicParams.full_force``)."""
    s = float(np.clip(force / full_force, -1.0, 1.0))
    grey = np.array([0.6, 0.6, 0.62])
    end = np.array([0.9, 0.15, 0.1]) if s >= 0 else np.array([0.1, 0.3, 0.95])
    return np.append(grey + abs(s) ** 0.5 * (end - grey), 1.0)


class Painter:
    """Draws frames of a scene from positions and cylinder forces.

    Args:
      scene: ``"fixed"`` or ``"slider"``.
      width, height: pixels.
      camera: a camera of the scene (both scenes have ``side``, framing the leg).
    """

    def __init__(self, scene: str, *, width: int = 640, height: int = 480, camera: str = "side") -> None:
        for name, value in (("width", width), ("height", height)):
            if not (isinstance(value, int) and 16 <= value <= 4096):
                raise ValueError(f"{name} must be a whole number of pixels in [16, 4096], got {value!r}")
        self.model, self.index = leg_model.load(scene)
        if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(f"the {scene} scene has no camera named {camera!r}")
        self.model.tendon_width[self.index.tendon] = 0.014
        self.data = mujoco.MjData(self.model)
        self.camera = camera
        self.renderer = mujoco.Renderer(self.model, height, width)
        self.font = ImageFont.load_default(size=max(12, height // 24))
        self.stroke = max(1, height // 240)  # px of dark outline, so the time reads on the sky and on the table

    def frame(self, qpos: np.ndarray, forces: np.ndarray, time: float) -> np.ndarray:
        """(height, width, 3) uint8 image of the leg at ``qpos`` with cylinder ``forces`` (2,) N, at ``time`` s."""
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        mujoco.mj_tendon(self.model, self.data)
        for j, t in enumerate(self.index.tendon):
            self.model.tendon_rgba[t] = force_colour(forces[j])
        self.renderer.update_scene(self.data, camera=self.camera)
        image = Image.fromarray(self.renderer.render())
        ImageDraw.Draw(image).text((10, 8), f"t = {time:6.3f} s", fill=(255, 255, 255), font=self.font,
                                   stroke_width=self.stroke, stroke_fill=(0, 0, 0))
        return np.asarray(image)

    def close(self) -> None:
        self.renderer.close()


class RenderError(ValueError):
    """No OpenGL context could be made; the message names the backend (``MUJOCO_GL``) and what to try."""


def open_painter(scene: str, *, width: int = 640, height: int = 480, camera: str = "side") -> Painter:
    """A ``Painter``, or a ``RenderError`` with a one-line reason when this process cannot render (``MUJOCO_GL=glfw``
    without a display, EGL or OSMesa libraries missing). Make it before long work, to fail before that work."""
    backend = os.environ.get("MUJOCO_GL", "glfw")
    with warnings.catch_warnings(record=True) as caught:  # GLFW reports its reason as a warning
        warnings.simplefilter("always")
        try:
            painter = Painter(scene, width=width, height=height, camera=camera)
        except ValueError:
            raise
        except Exception as error:  # noqa: BLE001: any failure to create a context means no video
            first = str(caught[0].message) if caught else f"{type(error).__name__}: {error}"  # GLFW's says why
            quoted = re.search(r"b'(.*)'", first)  # GLFW's "(65550) b'X11: ...'"
            reason = (quoted[1] if quoted else first).splitlines()[0][:160]
            raise RenderError(
                f"cannot render a video with MUJOCO_GL={backend}: no OpenGL context ({reason}); without a display, "
                "set MUJOCO_GL=egl (Debian packages libegl1, libopengl0, libgl1-mesa-dri) or leave MUJOCO_GL unset"
            ) from None
    for w in caught:  # nothing went wrong: pass the warnings on
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return painter


def check_video_path(path: str | pathlib.Path, *, name: str = "video file") -> pathlib.Path:
    """``path`` as a Path if it names a new ``.mp4`` or ``.gif`` file in an existing folder, else ValueError
    (whose message starts with ``name`` and the path)."""
    path = pathlib.Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"{name} {path}: the name must end in {' or '.join(FORMATS)}")
    if path.exists():
        raise ValueError(f"{name} {path}: exists; nothing is overwritten, choose another name")
    if not path.parent.is_dir():
        raise ValueError(f"{name} {path}: the folder {path.parent} does not exist")
    return path


def video_target(path: str | pathlib.Path, fps: int, *,
                 names: tuple[str, str] = ("video file", "fps")) -> pathlib.Path:
    """The file a video of ``path`` at ``fps`` will be written to, every check done: a new ``.mp4`` or ``.gif`` in an
    existing folder (an ``.mp4`` becomes a ``.gif`` beside it without PyAV), 30 or 60 fps, and 30 fps for a GIF.

    Raises:
      ValueError: naming the file and the rate as ``names`` (for a command line: ``("--video", "--fps")``).
    """
    video, rate = names
    if not (isinstance(fps, int) and not isinstance(fps, bool) and fps in RATES):
        raise ValueError(f"{rate} must be 30 or 60, got {fps!r}")
    path = check_video_path(path, name=video)
    fallback = ""
    if path.suffix.lower() == ".mp4":
        try:
            import av  # noqa: F401, PLC0415
        except ImportError:
            path = check_video_path(path.with_suffix(".gif"), name=video)
            fallback = " (PyAV is not installed: the MP4 becomes a GIF)"
    if path.suffix.lower() == ".gif" and fps != 30:
        raise ValueError(f"{video} {path} with {rate} {fps}{fallback}: a GIF counts frame delays in 10 ms steps and "
                         f"players stretch delays under 20 ms, so it cannot play at {fps} fps; use {rate} 30, or an "
                         ".mp4 file")
    return path


def gif_delays(count: int, fps: int) -> list[int]:
    """Per-frame delays in ms for ``count`` frames at ``fps``, in GIF's 10 ms steps, such that the first k frames
    last k/fps rounded to 10 ms: 30, 40, 30, 30, 40, 30, ... at 30 fps, so the GIF plays as long as the run."""
    ends = [(200 * k + fps) // (2 * fps) for k in range(count + 1)]  # round(100 k / fps) centiseconds
    return [10 * (b - a) for a, b in zip(ends, ends[1:])]


def write_video(frames: Iterable[np.ndarray], path: str | pathlib.Path, fps: int) -> pathlib.Path:
    """Encode ``frames`` (uint8, H × W × 3) to ``path``: H.264 MP4 (``.mp4``, with PyAV's bundled FFmpeg) or GIF
    (``.gif``, 30 fps, delays that keep the duration: ``gif_delays``). Without PyAV an MP4 request falls back to a
    GIF beside it. Returns the file written."""
    path = video_target(path, fps)
    frames = iter(frames)
    if path.suffix.lower() == ".gif":
        images = [Image.fromarray(f) for f in frames]
        if not images:
            raise ValueError("no frames to write")
        images[0].save(path, save_all=True, append_images=images[1:], duration=gif_delays(len(images), fps),
                       loop=0)
        return path
    import av  # noqa: PLC0415  (only the MP4 path needs it)

    with av.open(str(path), mode="w") as container:
        stream = None
        for f in frames:
            if stream is None:
                stream = container.add_stream("libx264", rate=fps)
                stream.height, stream.width = f.shape[0] - f.shape[0] % 2, f.shape[1] - f.shape[1] % 2
                stream.pix_fmt = "yuv420p"
            even = np.ascontiguousarray(f[: stream.height, : stream.width])
            container.mux(stream.encode(av.VideoFrame.from_ndarray(even, format="rgb24")))
        if stream is None:
            raise ValueError("no frames to write")
        container.mux(stream.encode())
    return path


def frame_times(time: np.ndarray, fps: int) -> np.ndarray:
    """The times (s) of the frames at ``fps`` over a run sampled at ``time`` (T,) s: from its first sample to its
    last."""
    return np.arange(time[0], time[-1] + 1e-9, 1.0 / fps)


def paint(painter: Painter, time: np.ndarray, qpos: np.ndarray, forces: np.ndarray, *,
          fps: int = 30) -> Iterator[np.ndarray]:
    """Frames at ``fps`` (``len(frame_times(time, fps))`` of them) from a recorded run: ``time`` (T,) s, ``qpos``
    (T, nq), ``forces`` (T, 2) N, drawn by ``painter`` (which stays open)."""
    for t in frame_times(time, fps):
        k = min(int(np.searchsorted(time, t - 1e-9)), len(time) - 1)
        yield painter.frame(qpos[k], forces[k], time[k])


def frames_of(scene: str, time: np.ndarray, qpos: np.ndarray, forces: np.ndarray, *, fps: int = 30,
              width: int = 640, height: int = 480, camera: str = "side") -> Iterator[np.ndarray]:
    """Frames at ``fps`` from a recorded run: ``time`` (T,) s, ``qpos`` (T, nq), ``forces`` (T, 2) N."""
    painter = open_painter(scene, width=width, height=height, camera=camera)
    try:
        yield from paint(painter, time, qpos, forces, fps=fps)
    finally:
        painter.close()


class VideoRecorder:
    """Records a ``Simulator`` as it runs: call ``capture()`` after every ``step``; ``save(path)`` writes the video.

    Only the positions and forces are kept (a few numbers per frame); frames are drawn when saved.
    """

    def __init__(self, sim: Simulator, *, fps: int = 30) -> None:
        if not (isinstance(fps, int) and not isinstance(fps, bool) and fps in RATES):
            raise ValueError(f"fps must be 30 or 60 (a whole number), got {fps!r}")
        self.sim, self.fps = sim, fps
        self._resets = sim.resets
        self._times: list[float] = []
        self._qpos: list[np.ndarray] = []
        self._forces: list[np.ndarray] = []

    def capture(self) -> None:
        """Keep the current state if a frame is due: the first capture, then every 1/fps s of simulated time."""
        t = self.sim.time
        if self.sim.resets != self._resets:
            raise ValueError("the simulator was reset after this recorder was made: start a new VideoRecorder")
        if self._times and t < self._times[0] + len(self._times) / self.fps - 0.5 * CONTROL_TIMESTEP:
            return
        self._times.append(t)
        self._qpos.append(self.sim.data.qpos.copy())
        self._forces.append(self.sim.hydraulic_force)

    def save(self, path: str | pathlib.Path, *, width: int = 640, height: int = 480) -> pathlib.Path:
        """Draw and encode the captured frames."""
        if not self._times:
            raise ValueError("nothing captured: call capture() after each step")
        video_target(path, self.fps)
        painter = open_painter(self.sim.scene, width=width, height=height)
        try:
            frames = (painter.frame(q, f, t) for q, f, t in zip(self._qpos, self._forces, self._times))
            return write_video(frames, path, self.fps)
        finally:
            painter.close()

