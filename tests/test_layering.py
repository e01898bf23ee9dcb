"""Import layering: configuration modules are pure data and pull in no solver.

Each case imports one module in a fresh interpreter (``sys.modules`` of the test process already
holds everything) and checks which modules that import loaded. The layers, bottom up:
``bridges.base`` (standard library only) ← ``irregularities`` (numpy/scipy, no bridge code) ←
the scenario modules (numpy, no Exudyn, no FE) ← the solver.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def loaded_by(module: str) -> set[str]:
    """Names in ``sys.modules`` after ``import module`` in a fresh interpreter."""
    code = f"import json, sys; import {module}; print(json.dumps(sorted(sys.modules)))"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT,
                         check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def _top(mods: set[str], name: str) -> set[str]:
    return {m for m in mods if m == name or m.startswith(name + ".")}


def test_base_layer_is_standard_library_only():
    mods = loaded_by("bridges.base.schema")
    assert not _top(mods, "numpy")
    assert _top(mods, "bridges") <= {"bridges", "bridges.base", "bridges.base.errors", "bridges.base.schema"}


def test_irregularities_use_only_the_base_layer_of_bridges():
    mods = loaded_by("irregularities")
    other = {m for m in _top(mods, "bridges") if m != "bridges" and not m.startswith("bridges.base")}
    assert not other, f"irregularities pulls in {sorted(other)}"
    assert not _top(mods, "exudyn")


@pytest.mark.parametrize("module", ["trainmbs.scenario", "trainmbs.earthquake", "trainmbs.consist",
                                    "trainmbs.vehicle_types"])
def test_scenario_modules_load_no_solver(module):
    mods = loaded_by(module)
    assert not _top(mods, "exudyn"), f"{module} pulls in Exudyn"
    fe = {"bridges.ffrf", "bridges.seismic", "bridges.build", "bridges.cache", "bridges.modal_basis"} & mods
    assert not fe, f"{module} pulls in the FE/solver modules {sorted(fe)}"
