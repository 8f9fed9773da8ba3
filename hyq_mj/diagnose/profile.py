"""The start states profiled out of a fit, to first order.

A window's start state (angles, velocities, chamber pressures) is fitted to its head under some model
(``compare.estimate.fit``). Judged from start states fitted under the nominal model, a candidate's true value can
look worse than the nominal one: the nominal start states absorbed part of the effect in the head, and the
candidate's prediction from them carries that error through the window (measured on a blind case hiding a spool
at 0.68 of its bandwidth: from the nominal start states the training cost at 0.68 was 1.4x the nominal model's,
from start states re-estimated under 0.68 it was 0.21x). Re-estimating the start states for every trial of a fit is
what multiple shooting would do, at a batched state fit per trial.

``Profile`` does it to first order: at the model the start states were fitted under, the sensitivities of each
window's head residual (``J_h``) and of its evaluated residual (``J_e``) to its free start states are taken by
finite differences, all windows and columns one batch. A trial whose head prediction differs by ``δr_h`` from the
profile's own moves the start states by the Gauss-Newton step ``Δx = -(J_hᵀJ_h + J_sᵀJ_s + J_pᵀJ_p)⁻¹ J_hᵀ δr_h``
(``J_s`` anchors the start sample to its measurement, ``J_p`` is the prior of unmeasured pressures, as in the state
fit), and its evaluated residual becomes ``r_e + J_e Δx``. At the profile's own model nothing changes; a held-out
judgement still restarts every model from start states fitted under it (``Windowset.restarted``).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Sequence

import numpy as np

from hyq_mj.compare.estimate import PRIOR_PRESSURE, STEPS
from hyq_mj.compare.simulate import STATE
from hyq_mj.engine.effects.base import Effect

if TYPE_CHECKING:
    from hyq_mj.diagnose.fit import Windowset

FREE = (0, 1, 2, 3, 4, 5, 6, 7)  # the start-state columns the state fit frees: angles, velocities, chamber pressures
DAMPING = 1e-3  # Marquardt's diagonal damping of the normal matrix (the state fit starts there too)


@dataclasses.dataclass(frozen=True)
class Profile:
    """First-order start-state sensitivities of a set of windows.

    Attributes:
      head: (K, h, C) the head channels predicted under the profile's model from the current start states.
      weight: (K, h, C) the head samples' weights over their noise std (0 past the recording's end).
      gain: (K, F, h C) ``-(JᵀJ)⁻¹ J_hᵀ``: the start-state step per change of the head residual.
      lift: (K, n C, F) ``J_e``: the evaluated residual's change per start-state step.
    """

    head: np.ndarray
    weight: np.ndarray
    gain: np.ndarray
    lift: np.ndarray

    def subset(self, rows: np.ndarray) -> "Profile":
        return Profile(head=self.head[rows], weight=self.weight[rows], gain=self.gain[rows], lift=self.lift[rows])

    def corrected(self, head: np.ndarray, residuals: np.ndarray) -> np.ndarray:
        """(R, K, n, C) evaluated ``residuals`` corrected for the start-state step that the predicted ``head``
        (R, K, h, C) asks for."""
        r, k = head.shape[:2]
        dr_head = -((head - self.head[None]) * self.weight[None]).reshape(r, k, -1)  # residual = measured - predicted
        dx = np.einsum("kfm,rkm->rkf", self.gain, dr_head)
        return residuals + np.einsum("kmf,rkf->rkm", self.lift, dx).reshape(residuals.shape)


def profile(windows: "Windowset", effects: Sequence[Effect], fixed: np.ndarray) -> Profile:
    """The ``Profile`` of ``windows`` (start states fitted under the model ``effects``); ``fixed`` (K, 9) marks the
    start-state columns the state fit held (``Windowset.held_states``)."""
    obs = windows.replay.observations
    base = windows.replay.windows
    k, free = len(windows), list(FREE)
    h = base.head
    steps = STEPS[free]
    x = np.tile(windows.x, (len(free) + 1, 1))
    for m, col in enumerate(free):
        x[(m + 1) * k : (m + 2) * k, col] += steps[m]
    channels = windows.channels([tuple(effects)] * (len(free) + 1), x=x)  # (F + 1, K, S, C)
    at = base.starts[windows.index][:, None] + 1 + np.arange(h)[None, :]
    inside = (at < base.total)[..., None]
    at = np.minimum(at, base.total - 1)
    weight = obs.weight[at] / obs.sigma * inside  # (K, h, C)
    head = channels[:, :, :h]
    evaluated = channels[:, :, windows.evaluated]
    valid = np.isfinite(windows.observed)
    j_head = -((head[1:] - head[:1]) * weight[None]).reshape(len(free), k, -1) / steps[:, None, None]
    j_eval = -np.where(valid[None], (evaluated[1:] - evaluated[:1]) / obs.sigma, 0.0).reshape(len(free), k, -1)
    j_eval = j_eval / steps[:, None, None]
    j_head, j_eval = j_head.transpose(1, 2, 0), j_eval.transpose(1, 2, 0)  # (K, M, F)
    held = np.asarray(fixed, dtype=bool)[:, free]
    j_head = j_head * ~held[:, None, :]
    j_eval = j_eval * ~held[:, None, :]
    normal = np.einsum("kmi,kmj->kij", j_head, j_head)
    # the start sample anchors the angles (and the pressures where measured) to their measurement; an unmeasured
    # pressure has its prior instead
    start = obs.weight[at[:, 0] - 1] / obs.sigma  # (K, C)
    for m, col in enumerate(free):
        name = STATE[col]
        if name in obs.names:
            normal[:, m, m] += start[:, obs.names.index(name)] ** 2
        elif name.startswith("p_"):
            normal[:, m, m] += 1.0 / PRIOR_PRESSURE ** 2
    normal = normal * ~held[:, None, :] * ~held[:, :, None]
    diag = np.einsum("kii->ki", normal)
    normal = normal + (DAMPING * diag + (diag == 0))[:, :, None] * np.eye(len(free))
    gain = -np.linalg.solve(normal, j_head.transpose(0, 2, 1))  # (K, F, M_h)
    return Profile(head=head[0], weight=weight, gain=gain, lift=j_eval)
