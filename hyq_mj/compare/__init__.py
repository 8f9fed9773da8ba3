"""Comparing the simulator with recordings of the leg: replay without drift, and where the two part.

``replay.replay(recording)`` replays a recording by multiple shooting (every window re-started from an estimated
state, all windows one engine batch); ``locate.locate(replay)`` judges the residuals against the noise floor, per
channel, per window, per operating condition and per equation; ``python -m hyq_mj.compare RECORDING`` writes both
as ``comparison.json`` and ``report.html``.
"""
