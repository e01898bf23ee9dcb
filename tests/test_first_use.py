"""First use: `python -m trainmbs`, `--version`, and a start-up that loads no heavy module before a
command needs it (`trainmbs --help`, `trains`, `modes` answer in well under a second)."""
import json
import subprocess
import sys

import trainmbs

# Heavy modules that `import trainmbs.cli` loaded before (3.2 s for `trainmbs --help` on the
# 2-core development machine, 0.6 s after): they now load when a command needs them.
HEAVY = ["rerun", "exudyn", "scipy.signal", "scipy.integrate", "xarray", "pandas", "matplotlib"]


def _loaded_after(code: str) -> list[str]:
    """Heavy modules present in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_cli_import_loads_no_heavy_module():
    assert _loaded_after("import trainmbs.cli") == []


def test_trains_command_loads_no_heavy_module():
    assert _loaded_after("from trainmbs.cli import main\nmain(['trains'])") == []


def test_scenario_loading_needs_no_scipy_signal_pandas_or_rerun():
    # `trainmbs modes` loads the scenario and the (cached) modal basis only
    loaded = _loaded_after("from trainmbs.scenario import load_scenario\nload_scenario()")
    assert not {"rerun", "scipy.signal", "pandas", "matplotlib", "xarray"} & set(loaded)


def test_python_dash_m_and_version():
    out = subprocess.run([sys.executable, "-m", "trainmbs", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == f"trainmbs {trainmbs.__version__}"
    out = subprocess.run([sys.executable, "-m", "trainmbs", "trains"], capture_output=True, text=True)
    assert out.returncode == 0 and "HSLM-A1" in out.stdout


def test_lazy_package_attributes():
    from trainmbs.scenario import Scenario, load_scenario
    assert trainmbs.Scenario is Scenario and trainmbs.load_scenario is load_scenario
