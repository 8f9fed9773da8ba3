"""The figures (hyq_mj.figures.experiment, hyq_mj.figures.tuning): built on bare Figure objects without choosing a backend,
legends off the data, Fig. 5's workspaces and points told apart, titles, units and legends that explain the marks;
and the Fig. 7 fit that follows the phase as well as the magnitude."""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys
import types

import control
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from hyq_mj.figures import experiment as figures
from hyq_mj.figures import tuning as figures_tuning
from hyq_mj.design.agreement import SineComparison, StepComparison
from hyq_mj.control.paper import FULL_SCALE, OPERATING_POINTS
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.leg.conventions import model_from_paper
from hyq_mj.experiments.tracking import Run
from hyq_mj.experiments.gait import CycloidGait
from hyq_mj.design.valve_bench import FrequencyResponse, fit_third_order_lag, frequency_response, third_order_lag

PACKAGE = pathlib.Path(figures.__file__).parent


def _rendered(fig: Figure):
    assert isinstance(fig, Figure)
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _data_in_display(fig: Figure) -> np.ndarray:
    """Every drawn line of every axes (curves, markers, reference lines) in display coordinates, densified between
    its vertices, kept where it lies inside its axes."""
    out = []
    for ax in fig.axes:
        box = ax.bbox
        for line in ax.get_lines():
            xy = np.column_stack([np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)])
            xy = line.get_transform().transform(xy)
            xy = xy[np.all(np.isfinite(xy), axis=1)]
            if len(xy) > 1 and line.get_linestyle() not in ("None", "", " "):
                s = np.linspace(0.0, 1.0, 25)[:, None, None]
                xy = (xy[:-1] * (1 - s) + xy[1:] * s).reshape(-1, 2)
            inside = (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)
            out.append(xy[inside])
    return np.concatenate(out) if out else np.zeros((0, 2))


def assert_legends_clear_of_data(fig: Figure) -> None:
    renderer = _rendered(fig)
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends, "the figure has no legend"
    points = _data_in_display(fig)
    assert len(points) > 100
    for legend in legends:
        box = legend.get_window_extent(renderer)
        inside = (points[:, 0] > box.x0) & (points[:, 0] < box.x1) & (points[:, 1] > box.y0) & (points[:, 1] < box.y1)
        assert not inside.any(), f"{inside.sum()} data points under the legend {box}"
        assert fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1 and fig.bbox.y0 <= box.y0 and box.y1 <= fig.bbox.y1


def _legend_texts(fig: Figure) -> list[str]:
    return [t.get_text() for legend in fig.legends for t in legend.get_texts()]


# --- synthetic inputs: the figures only read a few fields ---------------------------------------------------------


def _run(controller: str = "pid", lag: float = 0.1) -> Run:
    t = np.arange(0.0, 4.0, 1e-3)
    gait = CycloidGait()
    reference = gait.joint_angles(t)
    q = gait.joint_angles(t - lag)
    n = len(t)
    return Run(controller, t, reference, q, np.zeros((n, 2)), np.zeros((n, 2, 2)), np.zeros(n), np.zeros((n, 2)),
               np.zeros((n, 2)), None, 2.0, {}, np.zeros((2, 2), int))


def _designs():
    s = control.tf("s")

    def point(k: float):
        plant = k / (s * (s / 60 + 1) * ((s / 80) ** 2 + 0.2 * s / 80 + 1))
        plants = types.SimpleNamespace(flowing=(plant, 0.8 * plant), closed=1.1 * plant)
        return types.SimpleNamespace(plants=plants, tuning=types.SimpleNamespace(gains=(0.1, 0.03, 0.0)))

    return tuple((point(20.0 * (1 + i)), point(10.0 * (1 + i))) for i in range(3))


def _bench_response(amplitude: float, lag=(36.0, 0.4, 25.0)) -> FrequencyResponse:
    f = np.array([1, 2, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 60, 70], float)
    h = third_order_lag(f, *lag) * np.where(f > 45, 0.05, 1.0)  # a collapsed tail, as at ±5 V
    return FrequencyResponse(f, h, amplitude, lag, 35.0)


# --- item 7: no backend chosen, no pyplot -------------------------------------------------------------------------


def test_no_module_of_the_package_chooses_a_backend_or_uses_pyplot():
    for path in PACKAGE.rglob("*.py"):
        text = path.read_text()
        assert not re.search(r"matplotlib\.use\(|\buse\(\s*[\"']agg", text, re.IGNORECASE), path
        assert not re.search(r"import\s+matplotlib\.pyplot|from\s+matplotlib\s+import\s+pyplot", text), path


def test_importing_the_figure_modules_leaves_the_backend_alone():
    """A notebook's or a user's backend stays as it was (python-control imports pyplot itself; that chooses none)."""
    code = "import matplotlib; import hyq_mj.figures.experiment, hyq_mj.figures.tuning; print(matplotlib.get_backend())"
    env = dict(os.environ, MPLBACKEND="svg")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.split()[-1] == "svg"


# --- item 7: Fig. 5 -------------------------------------------------------------------------------------------------


def test_fig5_tells_hip_and_knee_points_apart_and_shows_the_pid_2_workspace(tmp_path):
    fig = figures.walking_cycle(CycloidGait(), Workspaces.paper(), tmp_path / "fig5.png")
    assert (tmp_path / "fig5.png").stat().st_size > 10_000
    ax = fig.axes[0]
    # the PID 2 workspace is shaded in a colour that shows on a white page
    colours = {tuple(np.round(p.get_facecolor()[:3], 3)) for p in ax.patches}
    pid2 = tuple(np.round(to_rgb(figures.WORKSPACE_COLOURS[1]), 3))
    assert pid2 in colours and np.mean(pid2) < 0.9
    assert len(colours) == 3
    # Table 2's points: three squares on the hip, three diamonds on the knee, in the joints' colours, at their values
    marks = {m: [ln for ln in ax.get_lines() if ln.get_marker() == m] for m in ("s", "D")}
    assert len(marks["s"]) == 3 and len(marks["D"]) == 3
    assert {to_rgb(ln.get_markerfacecolor()) for ln in marks["s"]} == {to_rgb("C0")}
    assert {to_rgb(ln.get_markerfacecolor()) for ln in marks["D"]} == {to_rgb("C3")}
    np.testing.assert_allclose([ln.get_ydata()[0] for ln in marks["s"]], [np.degrees(p[0]) for p in OPERATING_POINTS])
    np.testing.assert_allclose([ln.get_ydata()[0] for ln in marks["D"]], [np.degrees(p[1]) for p in OPERATING_POINTS])
    texts = _legend_texts(fig)
    assert any("point, hip" in t for t in texts) and any("point, knee" in t for t in texts)
    assert any("PID 2 workspace" in t for t in texts)
    assert_legends_clear_of_data(fig)


def test_fig5_with_each_joint_on_its_own_angle(tmp_path):
    fig = figures.walking_cycle(CycloidGait(), Workspaces.paper(selector=None), tmp_path / "fig5.png")
    assert len(fig.axes) == 2
    assert_legends_clear_of_data(fig)


# --- item 7: Fig. 8 (both), Fig. 9 ----------------------------------------------------------------------------------


def test_fig8_and_fig9_legends_are_off_the_curves(tmp_path):
    assert_legends_clear_of_data(figures.sine(_run("sine"), tmp_path / "fig8.png"))
    assert_legends_clear_of_data(figures.comparison(_run(), _run("gain_scheduled", 0.12), tmp_path / "fig9.png"))
    t = np.arange(0.0, 4.0, 1e-3)
    ref = model_from_paper(np.radians(np.column_stack([64 + 10 * np.sin(np.pi * t), 64 - 10 * np.sin(np.pi * t)])))
    comparison = SineComparison(t, ref, np.roll(ref, 100, axis=0), np.roll(ref, 50, axis=0), False)
    assert_legends_clear_of_data(figures_tuning.sine(comparison, tmp_path / "fig8_linear.png"))


def test_command_steps_legend_is_off_the_curves(tmp_path):
    t = np.linspace(0, 1, 200)
    steps = [StepComparison(np.radians([-3.0, 81.0]), j, 0.004, t, 0.2 * t * (1 - 0.1 * t), 0.2 * t) for j in (0, 1)]
    assert_legends_clear_of_data(figures_tuning.command_steps(steps, steps, tmp_path / "steps.png"))


# --- item 7: tuned_steps, plant_bode, Fig. 7 ------------------------------------------------------------------------


def test_tuned_steps_legend_explains_the_specification_marks(tmp_path):
    fig = figures_tuning.tuned_steps(_designs(), tmp_path / "tuned.png")
    texts = " | ".join(_legend_texts(fig))
    for words in ("rise: 80 % reached by 0.3 s", "settling band: ±5 %", "from 0.5 s", "overshoot bound: 10 %",
                  "extending", "retracting", "PID 1"):
        assert words in texts
    assert_legends_clear_of_data(fig)


def test_plant_bode_has_a_title_and_magnitudes_in_rad_per_volt(tmp_path):
    designs = _designs()
    fig = figures_tuning.plant_bode(designs, tmp_path / "plant.png")
    assert fig._suptitle is not None and "operating points" in fig._suptitle.get_text()
    mag = fig.axes[0]
    assert mag.get_ylabel() == "|θ / u| (dB re 1 rad/V)"
    assert all("(deg)" in ax.get_ylabel() for ax in fig.axes[2:])
    assert all(ax.get_xlabel() == "frequency (Hz)" for ax in fig.axes[2:])
    first = mag.get_lines()[0]
    f0 = first.get_xdata()[0]
    expected = 20 * np.log10(abs(control.evalfr(designs[0][0].plants.flowing[0], 2j * np.pi * f0)) / FULL_SCALE)
    assert first.get_ydata()[0] == pytest.approx(expected, abs=1e-6)
    assert_legends_clear_of_data(fig)


def test_valve_bode_draws_each_fit_in_its_points_colour_and_keeps_the_legend_off(tmp_path):
    fig = figures_tuning.valve_bode([_bench_response(1.0), _bench_response(0.5)], tmp_path / "fig7.png")
    mag, phase = fig.axes
    for ax in (mag, phase):
        lines = ax.get_lines()
        points = [ln for ln in lines if ln.get_marker() == "o" and ln.get_markerfacecolor() != "none"]
        fits = [ln for ln in lines if ln.get_linestyle() == "--"]
        assert [to_rgb(p.get_color()) for p in points] == [to_rgb(f.get_color()) for f in fits]
    assert fig._suptitle is not None
    assert_legends_clear_of_data(fig)


def test_fit_third_order_lag_recovers_a_known_lag():
    f = np.geomspace(1, 100, 20)
    lag = (36.0, 0.4, 25.0)
    np.testing.assert_allclose(fit_third_order_lag(f, third_order_lag(f, *lag)), lag, rtol=1e-5)


@pytest.mark.parametrize("amplitude", [1.0, 0.5])
def test_fig7_fit_follows_the_phase_points_as_well_as_the_magnitude(amplitude):
    """Where the response stands out (above -20 dB) the fitted lag is within 15° of every simulated phase and 0.2
    of every magnitude. The magnitude-only fit missed the ±5 V phases by up to 74° (and the ±10 V ones by 25°)."""
    r = frequency_response(amplitude=amplitude)
    strong = np.abs(r.response) > 0.1
    fitted = r.fitted(r.frequency)
    phase_miss = np.degrees(np.abs(np.angle(fitted[strong] / r.response[strong])))
    assert phase_miss.max() < 15.0
    assert np.abs(np.abs(fitted) - np.abs(r.response)).max() < 0.2
