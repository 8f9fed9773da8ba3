"""Headless video of the leg: MuJoCo's renderer through EGL when there is no display, the cylinders coloured by their
force, the simulated time on every frame; MP4 (H.264, encoded by PyAV's own FFmpeg) or GIF (Pillow).

Rendering never changes the simulation: frames are drawn from a copy of the model (whose colours change) and a
separate ``MjData`` that receives only the positions.
"""

from __future__ import annotations

import pathlib
from typing import Iterable, Iterator

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from hyq_mj import model as leg_model
from hyq_mj.simulator import CONTROL_TIMESTEP, Simulator

FORMATS = (".mp4", ".gif")
FULL_FORCE = 3216.0  # N: 16 MPa on the piston, the colour scale's end (IROS10 Table I)


def force_colour(force: float) -> np.ndarray:
    """RGBA for a cylinder force in N: red extending, blue retracting, grey at zero, saturated at ±3216 N."""
    s = float(np.clip(force / FULL_FORCE, -1.0, 1.0))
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
        ImageDraw.Draw(image).text((10, 8), f"t = {time:6.3f} s", fill=(255, 255, 255), font=self.font)
        return np.asarray(image)

    def close(self) -> None:
        self.renderer.close()


def check_video_path(path: str | pathlib.Path) -> pathlib.Path:
    """``path`` as a Path if it names a new ``.mp4`` or ``.gif`` file in an existing folder, else ValueError."""
    path = pathlib.Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"video file {path}: the name must end in {' or '.join(FORMATS)}")
    if path.exists():
        raise ValueError(f"video file {path} exists; nothing is overwritten, choose another name")
    if not path.parent.is_dir():
        raise ValueError(f"video file {path}: the folder {path.parent} does not exist")
    return path


def write_video(frames: Iterable[np.ndarray], path: str | pathlib.Path, fps: int) -> pathlib.Path:
    """Encode ``frames`` (uint8, H × W × 3) to ``path``: H.264 MP4 (``.mp4``, with PyAV's bundled FFmpeg) or GIF
    (``.gif``). Without PyAV an MP4 request falls back to a GIF beside it. Returns the file written."""
    path = check_video_path(path)
    if not (isinstance(fps, int) and fps in (30, 60)):
        raise ValueError(f"fps must be 30 or 60, got {fps!r}")
    frames = iter(frames)
    if path.suffix.lower() == ".mp4":
        try:
            import av  # noqa: F401, PLC0415
        except ImportError:
            path = check_video_path(path.with_suffix(".gif"))
    if path.suffix.lower() == ".gif":
        if fps != 30:
            raise ValueError(f"video file {path}: a GIF holds frame delays in 10 ms units; use 30 fps, or MP4 for 60")
        images = [Image.fromarray(f) for f in frames]
        if not images:
            raise ValueError("no frames to write")
        images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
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


def frames_of(scene: str, time: np.ndarray, qpos: np.ndarray, forces: np.ndarray, *, fps: int = 30,
              width: int = 640, height: int = 480, camera: str = "side") -> Iterator[np.ndarray]:
    """Frames at ``fps`` from a recorded run: ``time`` (T,) s, ``qpos`` (T, nq), ``forces`` (T, 2) N."""
    painter = Painter(scene, width=width, height=height, camera=camera)
    try:
        for t in np.arange(time[0], time[-1] + 1e-9, 1.0 / fps):
            k = min(int(np.searchsorted(time, t - 1e-9)), len(time) - 1)
            yield painter.frame(qpos[k], forces[k], time[k])
    finally:
        painter.close()


class VideoRecorder:
    """Records a ``Simulator`` as it runs: call ``capture()`` after every ``step``; ``save(path)`` writes the video.

    Only the positions and forces are kept (a few numbers per frame); frames are drawn when saved.
    """

    def __init__(self, sim: Simulator, *, fps: int = 30) -> None:
        if not (isinstance(fps, int) and fps in (30, 60)):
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
        painter = Painter(self.sim.scene, width=width, height=height)
        try:
            frames = (painter.frame(q, f, t) for q, f, t in zip(self._qpos, self._forces, self._times))
            return write_video(frames, path, self.fps)
        finally:
            painter.close()

