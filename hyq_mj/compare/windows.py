"""How a recording is cut into the windows of a multiple-shooting replay."""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Windows:
    """Restart windows over a recording of ``total`` samples.

    Window k re-starts the simulation at sample ``starts[k]``, fits its start state to the ``head`` samples after it
    (and the start sample itself), and predicts the ``length`` samples after the head: its evaluated samples,
    ``starts[k] + head + 1`` up to ``starts[k] + head + length`` (cut at the end of the recording). Starts are
    ``length`` apart, so the evaluated samples of successive windows tile the recording from sample ``head + 1``
    on, each predicted by one window that did not see it; the head of a window lies in the evaluated part of the
    one before.

    Attributes:
      starts: (K,) sample indices of the restarts.
      head: samples fitted after each start.
      length: samples evaluated per window.
      total: samples in the recording.
      tail: samples simulated past each window's evaluated part (the equations' filter needs them there).
    """

    starts: np.ndarray
    head: int
    length: int
    total: int
    tail: int = 0

    @classmethod
    def plan(cls, total: int, *, length: int, head: int, tail: int = 0) -> "Windows":
        """Windows of ``length`` evaluated samples after a ``head`` (and a ``tail``) over ``total`` samples."""
        if length < 1 or head < 0:
            raise ValueError(f"windows need length >= 1 and head >= 0 samples, got {length} and {head}")
        if total < head + 2:
            raise ValueError(f"a recording of {total} samples is too short for a head of {head} samples")
        starts = np.arange(0, total - head - 1, length)
        starts.flags.writeable = False
        return cls(starts=starts, head=int(head), length=int(length), total=int(total), tail=int(tail))

    def __len__(self) -> int:
        return int(self.starts.size)

    @property
    def steps(self) -> int:
        """Simulated steps per window (head, evaluated part, tail); the last window's end is padded."""
        return self.head + self.length + self.tail

    def evaluated(self, k: int) -> slice:
        """The recording's samples that window ``k`` predicts and is judged on."""
        a = int(self.starts[k]) + self.head + 1
        return slice(a, min(a + self.length, self.total))

    def covered(self, k: int) -> slice:
        """All the samples window ``k`` simulates: the start, the head and the evaluated part."""
        return slice(int(self.starts[k]), self.evaluated(k).stop)

    def commands(self, u: np.ndarray) -> np.ndarray:
        """(K, steps, 2) the commands of every window, the last one's tail held at the recording's last command."""
        out = np.empty((len(self), self.steps, u.shape[1]))
        for k, s in enumerate(self.starts):
            part = u[s + 1 : s + 1 + self.steps]
            out[k, : len(part)] = part
            out[k, len(part) :] = u[-1]
        return out

    def bounds(self, time: np.ndarray) -> np.ndarray:
        """(K, 2) start and end time of every window's evaluated part, s."""
        out = np.empty((len(self), 2))
        for k in range(len(self)):
            sl = self.evaluated(k)
            out[k] = time[sl.start], time[sl.stop - 1]
        return out
