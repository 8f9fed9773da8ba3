"""``python -m hyq_mj.diagnose DIR/*.csv --workers N`` and ``python -m hyq_mj.blind --workers N``: a campaign is one
task per recording on the sweep's cluster (in this process, or a LocalCluster of 2 processes on the loopback), one
report folder per recording and a summary table with one row per recording and the verdicts of the single runs; bad
options are one-line errors before any work."""

from __future__ import annotations

import csv
import json
import pathlib

import pytest

from hyq_mj.blind import __main__ as blind_cli
from hyq_mj.blind.synth import Synthesis, synthesise, write_csv
from hyq_mj.diagnose import __main__ as cli
from hyq_mj.diagnose.campaign import COLUMNS
from hyq_mj.engine import effects as fx

CANDIDATES = ["--candidates", "external_leakage", "--quiet"]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory) -> pathlib.Path:
    folder = tmp_path_factory.mktemp("campaign")
    # under the paper's loop, which the verdict's thresholds are calibrated on (under the P loop the valve stays shut
    # most of the time, and a right finding can leave more than Thresholds.ceiling: 'unexplained')
    write_csv(synthesise(Synthesis(duration=1.0, seed=7, controller="paper", effects=(
        fx.ExternalLeakage(conductance=((0.0, 0.0), (4e-13, 0.0))),))), folder / "leak.csv")
    write_csv(synthesise(Synthesis(duration=1.0, seed=8, controller="paper")), folder / "clean.csv")
    return folder


@pytest.fixture(scope="module")
def single(recordings, tmp_path_factory) -> dict[str, dict]:
    """Each recording's diagnosis.json from a single run, by stem."""
    out = {}
    for stem in ("clean", "leak"):
        folder = tmp_path_factory.mktemp(f"single-{stem}") / "o"
        assert cli.main([str(recordings / f"{stem}.csv"), "--out", str(folder)] + CANDIDATES) == 0
        out[stem] = json.loads((folder / "diagnosis.json").read_text(encoding="utf-8"))
    return out


def _table(out: pathlib.Path) -> list[dict]:
    rows = json.loads((out / "campaign.json").read_text(encoding="utf-8"))
    with open(out / "campaign.csv", newline="", encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    assert [r["recording"] for r in table] == [r["recording"] for r in rows]
    assert list(table[0]) == list(COLUMNS)
    return rows


def _check(rows: list[dict], out: pathlib.Path, single: dict[str, dict], stems: list[str]) -> None:
    assert [pathlib.Path(r["recording"]).stem for r in rows] == stems
    for row, stem in zip(rows, stems):
        assert row["error"] == "" and row["folder"] == stem
        data = json.loads((out / stem / "diagnosis.json").read_text(encoding="utf-8"))
        assert (out / stem / "report.html").is_file() and (out / stem / "model.json").is_file()
        assert row["verdict"] == data["verdict"] == single[stem]["verdict"]
        first = single[stem]["effects"][0] if single[stem]["effects"] else None
        assert row["effect"] == (first["label"] if first else "")
        assert row["joints"] == (" ".join(first["joints"]) if first else "")
        assert row["nrmse_before"] > 0 and row["nrmse_after"] > 0 and row["elapsed_s"] > 0


@pytest.mark.slow
def test_a_campaign_in_this_process_equals_the_single_run(capsys, tmp_path, recordings, single) -> None:
    out = tmp_path / "serial"
    assert cli.main([str(recordings / "cl*.csv"), "--workers", "0", "--out", str(out)] + CANDIDATES) == 0
    _check(_table(out), out, single, ["clean"])
    assert "1 recordings: 1 none" in capsys.readouterr().out


@pytest.mark.slow
def test_a_campaign_on_two_dask_workers_has_one_row_per_recording(capsys, tmp_path, recordings, single) -> None:
    out = tmp_path / "dask"
    argv = [str(recordings / "clean.csv"), str(recordings / "leak.csv"), "--workers", "2", "--out", str(out)]
    assert cli.main(argv + CANDIDATES) == 0
    rows = _table(out)
    _check(rows, out, single, ["clean", "leak"])
    assert rows[1]["verdict"] == "found" and rows[1]["joints"] == "knee"
    assert "2 Dask worker processes on 127.0.0.1" in capsys.readouterr().out


def _error(capsys, main, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


def test_bad_campaign_options_are_one_line_errors(capsys, tmp_path, recordings) -> None:
    out = tmp_path / "o"
    assert "matches no recording" in _error(capsys, cli.main, [str(recordings / "nothing*.csv"), "--out", str(out)])
    assert "no such recording" in _error(capsys, cli.main, [str(recordings / "leak.csv"),
                                                            str(recordings / "gone.csv"), "--out", str(out)])
    assert "cannot reach a Dask scheduler at tcp://127.0.0.1:1" in _error(
        capsys, cli.main, [str(recordings / "*.csv"), "--scheduler", "127.0.0.1:1", "--out", str(out)])
    assert "give one or the other" in _error(capsys, cli.main, [str(recordings / "*.csv"), "--scheduler",
                                                                "tcp://127.0.0.1:1", "--workers", "2"])
    assert "workers must be" in _error(capsys, cli.main, [str(recordings / "*.csv"), "--workers", "-1"])
    assert "scheduler address must look like" in _error(capsys, blind_cli.main, ["--scheduler", "not an address"])
    assert "give one or the other" in _error(capsys, blind_cli.main, ["--scheduler", "tcp://127.0.0.1:1",
                                                                      "--workers", "1"])
    assert not out.exists()
