"""Fixtures for the post-processing tests: a real results file written by `oddsweep run`.

The binary is $ODDSWEEP_BINARY, or build/oddsweep of this checkout. Without it the tests
fail (they do not skip): build it first with `cmake --build build --target oddsweep`.
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))  # `import postprocess.oddsweep_results` from any directory


BINARY = Path(os.environ.get("ODDSWEEP_BINARY", REPO / "build" / "oddsweep"))


def figure_script(name: str):
    """postprocess/figures/<name>.py as a module (its folder on sys.path, as when it is run as
    a file)."""
    sys.path.insert(0, str(REPO / "postprocess/figures"))
    spec = importlib.util.spec_from_file_location(f"{name}_figure",
                                                  REPO / "postprocess/figures" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def oddsweep_binary() -> Path:
    """The oddsweep executable under test; fails the test with how to build it if missing."""
    if not os.access(BINARY, os.X_OK):
        pytest.fail(f"no oddsweep executable at {BINARY}: build it with `cmake --build build "
                    f"--target oddsweep` or set ODDSWEEP_BINARY", pytrace=False)
    return BINARY


def run_oddsweep(study: Path, out: Path, threads: int) -> Path:
    """Runs `oddsweep run STUDY -o OUT` and returns OUT; fails the test if it fails."""
    binary = oddsweep_binary()
    run = subprocess.run([str(binary), "run", str(study), "-o", str(out),
                          "--threads", str(threads), "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, f"oddsweep run failed ({run.returncode}):\n{run.stderr}"
    return out


def run_config(tmp_path_factory, name: str) -> Path:
    """Runs configs/<name>.yaml on two threads into <a new temporary folder>/<name>.h5."""
    return run_oddsweep(REPO / "configs" / f"{name}.yaml",
                        tmp_path_factory.mktemp(name) / f"{name}.h5", threads=2)


@pytest.fixture(scope="session")
def oddsweep_run():
    """run_oddsweep, for tests that run a study themselves."""
    return run_oddsweep


@pytest.fixture(scope="session")
def small_study() -> Path:
    """A 3 x 2 odd-block sweep with recorded series and a threshold."""
    return REPO / "tests" / "data" / "results_small.yaml"


@pytest.fixture(scope="session")
def small_results(small_study, tmp_path_factory) -> Path:
    """The results file `oddsweep run` writes for small_study, on two threads."""
    return run_oddsweep(small_study, tmp_path_factory.mktemp("results") / "small.h5", threads=2)


def dataset_values(path: Path) -> dict:
    """Every dataset of a results file outside /provenance, by path: its dtype, shape and
    values (numbers as their bytes, so NaN equals NaN and -0 differs from 0; strings as
    text). How two files are judged equal: h5diff exits 0 also on objects it finds "not
    comparable". A file that cannot be opened fails the test (two missing files are not
    equal)."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        pytest.fail(f"dataset_values: cannot open {path}: {e}", pytrace=False)
    values = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and not name.startswith("provenance"):
            data = obj[()]
            if isinstance(data, np.ndarray) and data.dtype.kind != "O":
                values[name] = (data.dtype.str, data.shape, data.tobytes())
            else:
                values[name] = (str(obj.dtype), obj.shape, repr(np.asarray(data).tolist()))

    with f:
        f.visititems(visit)
    return values


def assert_same_values(a: Path, b: Path) -> None:
    """Two results files equal in every dataset outside /provenance, value by value; the
    message names the first dataset that differs or that only one file has."""
    in_a, in_b = dataset_values(a), dataset_values(b)
    assert in_a, f"{a} has no dataset"
    only = sorted(set(in_a) ^ set(in_b))
    assert not only, f"/{only[0]} is in one of {a}, {b} only"
    differ = [name for name in sorted(in_a) if in_a[name] != in_b[name]]
    assert not differ, f"/{differ[0]} differs between {a} and {b}"
