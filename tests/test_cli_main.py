"""``python -m hyq_mj``: the commands listed, one line each, and run by name."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hyq_mj import __main__ as cli


def test_python_m_hyq_mj_lists_the_commands():
    done = subprocess.run([sys.executable, "-m", "hyq_mj"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    listed = [line.split()[0] for line in done.stdout.splitlines() if line.startswith("  ")]
    assert listed == ["run", "tune", "demo"]


def test_a_command_runs_by_name_and_an_unknown_one_is_named(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["tune", "--seed", "-1"])  # handed to python -m hyq_mj.tune, whose parser refuses it
    assert stop.value.code == 2 and "--seed" in capsys.readouterr().err
    assert cli.main(["walk"]) == 2
    assert "unknown command 'walk'; choose one of run, tune, demo" in capsys.readouterr().err
