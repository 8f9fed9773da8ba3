"""Naming the physics a model of the leg left out: candidate effects fitted on training windows of a replay,
judged on held-out windows against the noise floor (``python -m hyq_mj.diagnose RECORDING``).

``candidates`` lists the effects tried, ``fit`` fits one on the replay's training windows, ``select`` scores and
ranks them on the held-out windows and gives the verdict, ``report`` writes ``diagnosis.json`` and ``report.html``.
"""
