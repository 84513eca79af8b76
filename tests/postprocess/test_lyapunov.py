"""The /lyapunov group of configs/odd_block_lyapunov.yaml as xarray opens it (read_lyapunov,
read_return_map), against the same file's /orbit group: on the odd block's stable limit cycle
the largest nontrivial Lyapunov exponent (the time shift projected out) is ln |mu| / T of the
largest nontrivial Floquet multiplier, and the return map of the hyperplane section is a fixed
point returning every period; the same values on one thread and on two.
"""

import subprocess

import numpy as np
import pytest

from conftest import REPO, assert_same_values, run_oddsweep
from postprocess.oddsweep_results import read_lyapunov, read_orbits, read_return_map


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("odd_block_lyapunov")
    study = REPO / "configs" / "odd_block_lyapunov.yaml"
    one = run_oddsweep(study, folder / "one.h5", threads=1)
    two = run_oddsweep(study, folder / "two.h5", threads=2)
    return one, two


def test_the_exponent_is_the_floquet_exponent_of_the_cycle(results):
    ds, orbits = read_lyapunov(results[0]), read_orbits(results[0])
    assert ds["exponent"].dims == ("xi",)
    assert ds["batch_exponent"].dims == ("xi", "batch")
    assert ds.sizes["batch"] == 10
    assert ds["ok"].all()
    assert ds.attrs["project"] == "time" and ds.attrs["section"] == "hyperplane"
    assert (ds["intervals"] == 60).all()
    floquet = np.log(orbits["largest_nontrivial"]) / orbits["period"]
    # to 1e-6 1/s: the batches' interval (~1e-10 wide) is narrower than the shooting's error
    np.testing.assert_allclose(ds["exponent"], floquet, rtol=0, atol=1e-6)
    assert (ds["exponent_error"] < 1e-8).all()
    assert (ds["exponent_lower"] < ds["exponent"]).all()
    assert (ds["exponent"] < ds["exponent_upper"]).all()
    assert (ds["exponent"] < -1).all()  # stable: perturbations decay faster than e^-t


def test_the_return_map_is_a_fixed_point(results):
    orbits = read_orbits(results[0])
    for job in range(3):
        crossings = read_return_map(results[0], job)
        assert crossings.sizes["time"] >= 55  # about 62 periods in 60 s
        np.testing.assert_allclose(crossings["return_time"][1:], orbits["period"][job],
                                   rtol=0, atol=1e-6)
        state = crossings["state"].values
        np.testing.assert_allclose(state, np.broadcast_to(state[0], state.shape), rtol=0,
                                   atol=1e-5)


def test_the_same_whatever_the_threads(results):
    assert_same_values(*results)


def test_the_return_map_figure(results, tmp_path):
    run = subprocess.run(["/usr/bin/python3",
                          str(REPO / "postprocess" / "figures" / "return_map.py"),
                          str(results[0]), "-o", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "odd_block_lyapunov_return_map.png").stat().st_size > 0
