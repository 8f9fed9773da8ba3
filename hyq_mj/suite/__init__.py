"""dm_control environments of the hydraulic leg, loaded by name as in ``dm_control.suite``.

    env = hyq_mj.suite.load("hyq_leg", "track_walk", task_kwargs={"random": 0})
"""

from __future__ import annotations

from dm_control.rl import control

from hyq_mj.suite import hyq_leg

_DOMAINS = {"hyq_leg": hyq_leg}
ALL_TASKS = tuple((name, task) for name, module in _DOMAINS.items() for task in module.SUITE)


def load(domain_name: str, task_name: str, task_kwargs: dict | None = None,
         environment_kwargs: dict | None = None) -> control.Environment:
    """The environment of ``task_name`` in ``domain_name``; an unknown name is a ``ValueError`` listing the known."""
    if domain_name not in _DOMAINS:
        raise ValueError(f"unknown domain {domain_name!r}: known domains are {sorted(_DOMAINS)}")
    tasks = _DOMAINS[domain_name].SUITE
    if task_name not in tasks:
        raise ValueError(f"unknown task {task_name!r} in domain {domain_name!r}: known tasks are {sorted(tasks)}")
    kwargs = dict(task_kwargs or {})
    if environment_kwargs is not None:
        kwargs["environment_kwargs"] = environment_kwargs
    return tasks[task_name](**kwargs)
