"""``python -m hyq_mj.demo``: the main job runs and prints the read-outs."""

from __future__ import annotations

import subprocess
import sys


def test_run_holds_and_moves_the_leg():
    out = subprocess.run([sys.executable, "-m", "hyq_mj.demo"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert any("hip pA/pB MPa" in line for line in lines)
    rows = [line for line in lines if line.strip()[:1].isdigit() and "simulated" not in line]
    assert len(rows) == 20  # one row per 100 ms
    summary = next(line for line in lines if line.startswith("tracking error RMS"))
    hip = float(summary.split("hip ")[1].split("°")[0])
    assert hip < 2.0  # degrees: it tracks the move


def test_run_rejects_a_bad_option():
    out = subprocess.run([sys.executable, "-m", "hyq_mj.demo", "--scene", "table"], capture_output=True, text=True)
    assert out.returncode == 2
    assert "invalid choice: 'table'" in out.stderr
