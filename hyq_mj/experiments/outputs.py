"""Writing a run's results: the output folder (never overwritten), metrics.json, the CSV time series, gain files."""

from __future__ import annotations

import dataclasses
import datetime
import pathlib

import numpy as np

from hyq_mj import _validate
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.paper import FULL_SCALE, normalised
from hyq_mj.experiments.tracking import JOINTS, Run
from hyq_mj.experiments.metrics import UNITS

CSV_COLUMNS = (
    "time_s", "ref_hip_rad", "ref_knee_rad", "q_hip_rad", "q_knee_rad", "u_hip", "u_knee",
    "p_hip_A_Pa", "p_hip_B_Pa", "p_knee_A_Pa", "p_knee_B_Pa", "p_supply_Pa",
)


class OutputError(ValueError):
    """A problem with an output folder or an input file, with a message that names it."""


@dataclasses.dataclass(frozen=True)
class RunDir:
    """An output folder and the folders that making it created (deepest first; none for an existing empty one)."""

    path: pathlib.Path
    created: tuple[pathlib.Path, ...]

    def files(self) -> list[str]:
        """The names in the folder, sorted."""
        return sorted(p.name for p in self.path.iterdir()) if self.path.is_dir() else []

    def remove_if_empty(self) -> bool:
        """Remove the folders this run created while they are empty; never a folder that was there before, never
        one with anything in it. True if the output folder is gone."""
        for folder in self.created:
            try:
                folder.rmdir()
            except OSError:  # not empty (or already gone): keep it and every folder above it
                break
        return not self.path.exists()


def _missing(path: pathlib.Path) -> tuple[pathlib.Path, ...]:
    """``path`` and those of its parents that do not exist, deepest first."""
    missing = []
    while not path.exists() and path != path.parent:
        missing.append(path)
        path = path.parent
    return tuple(missing)


def make_run_dir(out: str | None, *, root: pathlib.Path = pathlib.Path("runs")) -> RunDir:
    """Create the output folder: ``out`` if given (it must not exist or be empty), else ``runs/<timestamp>/``.

    An existing non-empty folder is never written into: that is an ``OutputError``.
    """
    if out is not None:
        path = pathlib.Path(out)
        try:
            if path.exists() and (not path.is_dir() or any(path.iterdir())):
                raise OutputError(f"--out {path}: exists and is not an empty folder; nothing is overwritten, choose "
                                  "another")
            created = _missing(path)
            path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputError(f"--out {path}: cannot create the folder ({error.strerror})") from None
        return RunDir(path, created)
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    for suffix in [""] + [f"-{i}" for i in range(1, 1000)]:
        path = root / f"{stamp}{suffix}"
        created = _missing(path)
        try:
            path.mkdir(parents=True)
            return RunDir(path, created)
        except FileExistsError:
            continue
        except OSError as error:
            raise OutputError(f"cannot create the run folder {path} ({error.strerror})") from None
    raise OutputError(f"could not find a free folder name under {root}")


def new_run_dir(out: str | None, *, root: pathlib.Path = pathlib.Path("runs")) -> pathlib.Path:
    """``make_run_dir(out, root=root).path``."""
    return make_run_dir(out, root=root).path


def interrupted(run_dir: RunDir, stage: str) -> str:
    """What a command stopped by Ctrl-C says: where it stopped, what it kept; an empty folder it made is removed."""
    if run_dir.remove_if_empty():
        return f"interrupted {stage}: nothing was written (removed the empty {run_dir.path}/)"
    files = run_dir.files()
    if not files:
        return f"interrupted {stage}: nothing was written ({run_dir.path}/ was there before and is kept)"
    return f"interrupted {stage}: kept {run_dir.path}/ with {', '.join(files)}"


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


GAIN_UNITS = "V/rad, V/(rad·s), V·s/rad on the ±10 V valve input, applied as given"


def volts(gains: PIDGains) -> dict[str, list[float]]:
    """Normalised gains as the JSON object ``read_gains`` reads: ``{"kp": [hip, knee], "ki": [..], "kd": [..]}`` in
    volts per rad ..."""
    v = gains.scaled((FULL_SCALE, FULL_SCALE))
    return {k: [float(x) for x in getattr(v, k)] for k in ("kp", "ki", "kd")}


def gains_document(pid: PIDGains | None = None, gain_scheduled: tuple[PIDGains, ...] | None = None) -> dict:
    """Normalised gains as the object ``read_gains`` reads (``run --gains``): either part may be left out."""
    doc: dict = {"units": GAIN_UNITS}
    if pid is not None:
        doc["pid"] = volts(pid)
    if gain_scheduled is not None:
        doc["gain_scheduled"] = [volts(g) for g in gain_scheduled]
    return doc


def read_gains(path: str) -> dict[str, object]:
    """Gains from a JSON file, in volts: ``{"pid": {"kp": [hip, knee], "ki": [...], "kd": [...]},
    "gain_scheduled": [three such objects, PID 1 to PID 3]}``; either key may be left out. Units V/rad, V/(rad·s),
    V·s/rad on the ±10 V valve input, applied as given (no scale factors). A document that holds that object under
    ``"gains"`` (the ``tune.json`` of ``python -m hyq_mj.tune``) is read from there, the rest ignored. Returns
    normalised ``PIDGains``."""
    file = pathlib.Path(path)
    try:
        data = _validate.read_json(file)
    except ValueError as error:
        raise OutputError(f"--gains {file}: {error}") from None
    where = str(file)
    if isinstance(data, dict) and "gains" in data:  # a tune.json, or any document that carries its gains there
        data, where = data["gains"], f"{file}: gains"
    if not isinstance(data, dict) or not ({"pid", "gain_scheduled"} & set(data)):
        raise OutputError(f"--gains {where}: expected an object with 'pid' and/or 'gain_scheduled'")
    unknown = set(data) - {"pid", "gain_scheduled", "units"}
    if unknown:
        raise OutputError(f"--gains {where}: unknown keys {sorted(unknown)} (known: pid, gain_scheduled, units)")
    out: dict[str, object] = {}
    if "pid" in data:
        out["pid"] = _gains(data["pid"], f"{where}: pid")
    if "gain_scheduled" in data:
        rows = data["gain_scheduled"]
        if not isinstance(rows, list) or len(rows) != 3:
            raise OutputError(f"--gains {where}: gain_scheduled must be a list of three gain sets (PID 1 to PID 3)")
        out["gain_scheduled"] = tuple(_gains(r, f"{where}: gain_scheduled[{i}]") for i, r in enumerate(rows))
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
