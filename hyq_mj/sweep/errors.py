"""The one error a user's mistake raises: a spec, an option or an output folder that cannot serve."""

from __future__ import annotations


class SweepError(ValueError):
    """A bad spec, option, scheduler address or output folder; the message is one line that names the culprit."""


class TaskError(RuntimeError):
    """A task failed on the cluster (an exception in it, or every worker it ran on died); one line."""
