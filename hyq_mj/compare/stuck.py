"""Joints that stick through a window's head: where the head cannot say where inside the encoder's step the joint
is.

A joint held by its seal friction shows one encoder level, so a fit to the head leaves its angle anywhere inside
that step (a uniform error of one quantisation std; the fit's least squares put it near the level's middle, which
is as good as the head can do). When the joint later breaks away, that error carries into the whole prediction:
measured on simulated recordings, windows whose joint stuck through the head left the angle 1.2-1.3 quantisation
stds from the truth, against 0.45 where it moved. The window before knows better: its evaluated part covers this
window's head, and its prediction saw the joint come to rest. So:

- a joint stuck from a window's start through its head starts at zero speed at its measured level during the fit
  (``stuck_joints``, the fit's ``fixed``: its velocity is otherwise unobservable, and a small start velocity that
  friction stops at once trades against the angle);
- after the first prediction, its start angle moves to where the window before predicted it at this window's
  start, kept inside the measured step (``chain``), and the windows that changed are predicted again. (Moving,
  in the same way, the angle of a joint that comes to rest only inside the head made no window better.)
"""

from __future__ import annotations

import numpy as np

from hyq_mj.compare.windows import Windows

STILL = 0.01  # rad/s: a predicted joint slower than this counts as resting


def stuck_joints(q: np.ndarray, windows: Windows, step: float) -> np.ndarray:
    """(K, 2) whether each joint sits on one encoder level (``step`` rad) from each window's start through its
    head (``q`` (T, 2) rad, measured)."""
    out = np.zeros((len(windows), 2), dtype=bool)
    for k, s in enumerate(windows.starts):
        out[k] = np.ptp(q[s : s + windows.head + 1], axis=0) < 0.5 * step
    return out


def chain(x: np.ndarray, windows: Windows, stuck: np.ndarray, predicted_q: np.ndarray, predicted_dq: np.ndarray,
          q: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Start angles of stuck joints moved to where the window before predicted them, inside the measured step.

    Windows are taken in order: a joint stuck since the window before's start carries that window's correction
    on.

    Args:
      x: (K, 9) fitted start states (stuck joints at their measured level, zero speed).
      windows: the windows.
      stuck: (K, 2) from ``stuck_joints``.
      predicted_q, predicted_dq: (T, 2) the stitched prediction (NaN where not predicted), rad and rad/s.
      q: (T, 2) measured angles, rad.
      step: the encoder step, rad.

    Returns:
      (x, changed): the new states (K, 9) and which windows changed (K,).
    """
    out = np.array(x, dtype=float)
    delta = np.zeros((len(windows), 2))
    for k, s in enumerate(windows.starts):
        for j in range(2):
            if not stuck[k, j]:
                continue
            source = predicted_q[s, j]
            if not (np.isfinite(source) and abs(predicted_dq[s, j]) < STILL):
                continue
            if k > 0 and stuck[k - 1, j] and np.ptp(q[windows.starts[k - 1] : s + 1, j]) < 0.5 * step:
                source += delta[k - 1, j]
            level = q[s, j]
            target = float(np.clip(source, level - 0.5 * step, level + 0.5 * step))
            delta[k, j] = target - out[k, j]
            out[k, j] = target
    return out, np.any(delta != 0, axis=1)
