"""The dependency floors: pyproject.toml's floors are the pins of .ci/floors.txt, which CI installs and tests."""

from __future__ import annotations

import pathlib
import re

import pytest

tomllib = pytest.importorskip("tomllib")  # Python 3.11 on
ROOT = pathlib.Path(__file__).resolve().parent.parent


def _floors() -> dict[str, str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    requirements = project["dependencies"] + project["optional-dependencies"]["test"]
    floors = {}
    for requirement in requirements:
        match = re.fullmatch(r"([A-Za-z0-9_.-]+)\s*>=\s*([0-9][0-9A-Za-z.]*)", requirement.strip())
        assert match, f"{requirement!r}: every dependency needs a floor of the form name>=version"
        floors[match[1].lower().replace("_", "-")] = match[2]
    return floors


def _pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / ".ci" / "floors.txt").read_text(encoding="utf-8").splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, version = line.split("==")
            pins[name.strip().lower().replace("_", "-")] = version.strip()
    return pins


def _release(version: str) -> tuple[int, ...]:
    parts = [int(p) for p in re.findall(r"\d+", version)[:3]]
    return tuple(parts + [0] * (3 - len(parts)))


def test_the_constraints_file_pins_every_floor():
    floors, pins = _floors(), _pins()
    assert set(pins) == set(floors)
    for name, floor in floors.items():
        assert _release(pins[name]) == _release(floor), f"{name}: pyproject says >={floor}, floors.txt pins {pins[name]}"


def test_the_floors_cover_what_the_code_needs():
    floors = _floors()
    assert _release(floors["mujoco"]) >= (3, 17, 0)  # mujoco.batch (BatchSimulator) first shipped in 3.17.0
    assert _release(floors["mujoco"]) >= (4, 0, 0)  # <default><tendon armature=...> loads from 4.0.0 on
    assert _release(floors["numpy"]) >= (2, 0, 0)  # numpy.trapezoid
    assert _release(floors["pillow"]) >= (10, 1, 0)  # ImageFont.load_default(size=...)
