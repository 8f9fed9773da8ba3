"""Writing a run's results: the output folder (never overwritten), metrics.json, the CSV time series, gain files."""

from __future__ import annotations

import datetime
import json
import pathlib

import numpy as np

from hyq_mj.control.pid import PIDGains
from hyq_mj.control.paper import normalised
from hyq_mj.experiment import JOINTS, Run
from hyq_mj.metrics import UNITS

CSV_COLUMNS = (
    "time_s", "ref_hip_rad", "ref_knee_rad", "q_hip_rad", "q_knee_rad", "u_hip", "u_knee",
    "p_hip_A_Pa", "p_hip_B_Pa", "p_knee_A_Pa", "p_knee_B_Pa", "p_supply_Pa",
)


class OutputError(ValueError):
    """A problem with an output folder or an input file, with a message that names it."""


def new_run_dir(out: str | None, *, root: pathlib.Path = pathlib.Path("runs")) -> pathlib.Path:
    """Create the output folder: ``out`` if given (it must not exist or be empty), else ``runs/<timestamp>/``.

    An existing non-empty folder is never written into: that is an ``OutputError``.
    """
    if out is not None:
        path = pathlib.Path(out)
        try:
            if path.exists() and (not path.is_dir() or any(path.iterdir())):
                raise OutputError(f"--out {path}: exists and is not an empty folder; nothing is overwritten, choose "
                                  "another")
            path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputError(f"--out {path}: cannot create the folder ({error.strerror})") from None
        return path
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    for suffix in [""] + [f"-{i}" for i in range(1, 1000)]:
        path = root / f"{stamp}{suffix}"
        try:
            path.mkdir(parents=True)
            return path
        except FileExistsError:
            continue
        except OSError as error:
            raise OutputError(f"cannot create the run folder {path} ({error.strerror})") from None
    raise OutputError(f"could not find a free folder name under {root}")


def write_csv(run: Run, path: pathlib.Path) -> None:
    """The run's time series, one row per 1 ms step; model convention, SI units (see the column names)."""
    columns = [run.time, run.reference[:, 0], run.reference[:, 1], run.q[:, 0], run.q[:, 1], run.command[:, 0],
               run.command[:, 1], run.pressures[:, 0, 0], run.pressures[:, 0, 1], run.pressures[:, 1, 0],
               run.pressures[:, 1, 1], run.supply_pressure]
    names = list(CSV_COLUMNS)
    if run.workspace is not None:
        columns += [run.workspace[:, 0], run.workspace[:, 1]]
        names += ["workspace_hip", "workspace_knee"]
    np.savetxt(path, np.column_stack(columns), delimiter=",", header=",".join(names), comments="",
               fmt=["%.3f"] + ["%.9g"] * (len(columns) - 1))


def reversals_per_cycle(run: Run) -> dict[str, float]:
    """Valve command direction reversals (through the closed band |u| < 0.01) per joint over the metric window."""
    window = run.time > run.time[-1] - run.period
    out = {}
    for j, joint in enumerate(JOINTS):
        u = run.command[window, j]
        signs = np.sign(u[np.abs(u) > 0.01])
        out[joint] = int(np.count_nonzero(np.diff(signs)))
    return out


def metrics_document(runs: dict[str, Run], borders_deg: dict[str, list[float]] | None) -> dict:
    """The content of metrics.json."""
    doc: dict = {}
    for name, run in runs.items():
        doc[name] = {joint: run.metrics[joint].as_dict() for joint in JOINTS}
    doc["units"] = dict(UNITS)
    doc["window_s"] = next(iter(runs.values())).period
    doc["switches_per_cycle"] = {}
    if "gain_scheduled" in runs and borders_deg is not None:
        run = runs["gain_scheduled"]
        doc["switches_per_cycle"] = {
            joint: {f"{border:.1f} deg": int(run.switches[j, b]) for b, border in enumerate(borders_deg[joint])}
            for j, joint in enumerate(JOINTS)
        }
    doc["valve_reversals_per_cycle"] = {name: reversals_per_cycle(run) for name, run in runs.items()}
    return doc


def read_gains(path: str) -> dict[str, object]:
    """Gains from a JSON file, in volts: ``{"pid": {"kp": [hip, knee], "ki": [...], "kd": [...]},
    "gain_scheduled": [three such objects, PID 1 to PID 3]}``; either key may be left out. Units V/rad, V/(rad·s),
    V·s/rad on the ±10 V valve input, applied as given (no scale factors). Returns normalised ``PIDGains``."""
    file = pathlib.Path(path)
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise OutputError(f"--gains {file}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise OutputError(f"--gains {file}: cannot be read as a text file ({error})") from None
    except json.JSONDecodeError as error:
        raise OutputError(f"--gains {file}: not valid JSON ({error})") from None
    if not isinstance(data, dict) or not ({"pid", "gain_scheduled"} & set(data)):
        raise OutputError(f"--gains {file}: expected an object with 'pid' and/or 'gain_scheduled'")
    unknown = set(data) - {"pid", "gain_scheduled", "units"}
    if unknown:
        raise OutputError(f"--gains {file}: unknown keys {sorted(unknown)} (known: pid, gain_scheduled, units)")
    out: dict[str, object] = {}
    if "pid" in data:
        out["pid"] = _gains(data["pid"], f"{file}: pid")
    if "gain_scheduled" in data:
        rows = data["gain_scheduled"]
        if not isinstance(rows, list) or len(rows) != 3:
            raise OutputError(f"--gains {file}: gain_scheduled must be a list of three gain sets (PID 1 to PID 3)")
        out["gain_scheduled"] = tuple(_gains(r, f"{file}: gain_scheduled[{i}]") for i, r in enumerate(rows))
    return out


def _gains(entry: object, where: str) -> PIDGains:
    if not isinstance(entry, dict) or set(entry) - {"kp", "ki", "kd"} or not {"kp", "ki", "kd"} <= set(entry):
        raise OutputError(f"--gains {where}: needs exactly the keys kp, ki, kd, each [hip, knee] in volts per rad")
    try:
        volts = PIDGains(kp=entry["kp"], ki=entry["ki"], kd=entry["kd"])
    except (ValueError, TypeError) as error:
        message = str(error).replace("normalised command per rad", "V/rad, V/(rad·s), V·s/rad")
        raise OutputError(f"--gains {where}: {message}") from None
    return normalised(volts)
