"""Fixtures for the fmpy tests of the pathsnap FMUs.

scripts/python_tests.sh builds everything and sets:

* PATHSNAP_FMU_DIR: the directory `pathsnap fmu --out` wrote the .fmu files to;
* PATHSNAP_NATIVE_RUN: the `native_plant_run` example (native plant, CSV on stdout);
* PATHSNAP_NATIVE_COSIM: the `native_cosim_run` example (native plant + controller loop, CSV);
* PATHSNAP_NATIVE_CELL: the `native_cell_run` example (a scenario run natively as the cell FMU
  runs it, its outputs as CSV);
* PATHSNAP_RECORD_SCENARIO: the `record_scenario` example (a scenario run natively, recorded
  for replay through the plant and controller FMUs).
* PATHSNAP_BIN: the `pathsnap` binary (e.g. `pathsnap identify`).
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest


def _required_path(var: str) -> Path:
    value = os.environ.get(var)
    if not value:
        pytest.fail(f"{var} is not set: run the Python tests with `bash scripts/python_tests.sh`")
    path = Path(value)
    if not path.exists():
        pytest.fail(f"{var}={value} does not exist: run `bash scripts/python_tests.sh`")
    return path


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    return _required_path("PATHSNAP_FMU_DIR")


def _fmu(fmu_dir: Path, model: str) -> str:
    path = fmu_dir / f"{model}.fmu"
    assert path.is_file(), f"{path} missing (did `pathsnap fmu` run?)"
    return str(path)


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir: Path) -> str:
    return _fmu(fmu_dir, "pathsnap_plant")


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir: Path) -> str:
    return _fmu(fmu_dir, "pathsnap_controller")


@pytest.fixture(scope="session")
def cell_fmu(fmu_dir: Path) -> str:
    return _fmu(fmu_dir, "pathsnap_cell")


@pytest.fixture(scope="session")
def pathsnap_bin() -> Path:
    return _required_path("PATHSNAP_BIN")


@pytest.fixture(scope="session")
def native_cell():
    """Runs a scenario natively as the cell FMU runs it (CLI arguments of `native_cell_run`);
    returns (column names, float64 array)."""
    exe = _required_path("PATHSNAP_NATIVE_CELL")

    def run(*args: str):
        out = subprocess.run([str(exe), *args], check=True, capture_output=True, text=True).stdout
        return _parse_csv(out)

    return run


@pytest.fixture
def init_errors(tmp_path):
    """Runs an FMU with start values that must fail `fmi2ExitInitializationMode`; returns the
    messages it logged with status fmi2Error (3), to assert that they name the problem."""

    def run(fmu: str, start_values: dict) -> list:
        from fmpy import extract, simulate_fmu
        from fmpy.fmi1 import FMICallException

        # Unpacked here: fmpy leaves its own temporary copy behind when a call fails.
        unpacked = tmp_path / Path(fmu).stem
        if not unpacked.exists():
            extract(fmu, unzipdir=str(unpacked))
        messages = []

        def logger(env, instance, status, category, message):
            messages.append((status, message.decode()))

        with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed"):
            simulate_fmu(str(unpacked), stop_time=0.01, start_values=start_values, logger=logger)
        return [m for s, m in messages if s == 3]

    return run


def _load_example(name: str):
    path = Path(__file__).resolve().parents[2] / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def fmpy_sweep():
    """The module examples/fmpy_sweep.py."""
    return _load_example("fmpy_sweep")


def _parse_csv(text: str):
    lines = text.strip().splitlines()
    names = lines[0].split(",")
    # float() parses Rust's shortest round-trip output to the exact double.
    data = np.array([[float(x) for x in line.split(",")] for line in lines[1:]], dtype=np.float64)
    return names, data


@pytest.fixture(scope="session")
def native_cosim():
    """Runs the native plant + controller loop with the given CLI arguments; returns (names, array)."""
    exe = _required_path("PATHSNAP_NATIVE_COSIM")

    def run(*args: str):
        out = subprocess.run([str(exe), *args], check=True, capture_output=True, text=True).stdout
        return _parse_csv(out)

    return run


@pytest.fixture(scope="session")
def fmpy_cosim():
    """The module examples/fmpy_cosim.py."""
    return _load_example("fmpy_cosim")


@pytest.fixture(scope="session")
def record_scenario():
    """Records a scenario natively for replay (`record_scenario --out DIR [ARGS]`); returns the
    example's stderr (its summary line)."""
    exe = _required_path("PATHSNAP_RECORD_SCENARIO")

    def run(out_dir, *args: str):
        return subprocess.run([str(exe), "--out", str(out_dir), *args], check=True, capture_output=True,
                              text=True).stderr

    return run


@pytest.fixture(scope="session")
def native_run():
    """Runs the native plant for `stop_time` seconds; returns (column names, float64 array)."""
    exe = _required_path("PATHSNAP_NATIVE_RUN")

    def run(stop_time: float):
        out = subprocess.run([str(exe), repr(stop_time)], check=True, capture_output=True, text=True).stdout
        return _parse_csv(out)

    return run
