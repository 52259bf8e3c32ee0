"""Shared fixtures of the electrodem pytest suite (run by ctest as python.pytest)."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture
def quickstart():
    return SCENARIOS / "quickstart.toml"


def free_particle(velocity=(0.0, 0.0, 0.0), g=(-9.81, 0.0, 0.0), scheme="verlet", **extra):
    """A one-particle scenario dict: no walls, no fields; gravity only (drag off)."""
    d = {
        "scenario": {"name": "free", "duration": 0.1, "output_interval": 0.02},
        "species": [{"name": "s", "density": 1000.0}],
        "particles": {
            "inline": [
                {"position": [0.5, 0.25, -0.125], "velocity": list(velocity), "radius": 0.01,
                 "species": "s"}
            ]
        },
        "drag": {"model": "none"},
        "gravity": {"g": list(g)},
        "integrator": {"scheme": scheme},
    }
    if scheme == "verlet":
        d["integrator"]["dt"] = 1e-3
    for k, v in extra.items():
        d[k] = v
    return d


def cli():
    """The CLI the suite compares against (ctest sets ELECTRODEM_CLI), or None."""
    path = os.environ.get("ELECTRODEM_CLI")
    return path if path and os.path.exists(path) else None
