"""The /lyapunov group of configs/odd_block_lyapunov.yaml as xarray opens it (read_lyapunov,
read_return_map), against the same file's /orbit group: on the odd block's stable limit cycle
the largest nontrivial Lyapunov exponent (the time shift projected out) is ln |mu| / T of the
largest nontrivial Floquet multiplier, and the return map of the hyperplane section is a fixed
point returning every period; the same values on one thread and on two. A rate's drift is in
its symmetry's unit (the free hexagon's translation_x: m), as the return map figure labels it.
"""

import subprocess

import numpy as np
import pytest

from conftest import REPO, assert_same_values, figure_script, run_oddsweep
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


HEXAGON_DRIFT = """study: hexagon_lyapunov_drift
model: hexagon_wheel
sweep:
  kappa_a: [0.03]
integrator:
  t_end: 1
lyapunov:
  transient: 1
  duration: 2
  renormalise: 0.5
  batches: 2
  rate: translation_x
"""


def test_the_drift_is_in_its_symmetrys_unit_and_the_figure_says_so(tmp_path):
    """The free hexagon cycling above its threshold with its rate along x: the drift and its
    rate carry the model's unit of translation_x (m, m/s), the centre stays where it started
    (no external force, started at rest: the momentum stays nil), and the return map figure
    labels its drift axes with that unit."""
    study = tmp_path / "drift.yaml"
    study.write_text(HEXAGON_DRIFT)
    path = run_oddsweep(study, tmp_path / "drift.h5", threads=1)
    ds, crossings = read_lyapunov(path), read_return_map(path, 0)
    drift = crossings["drift_translation_x"]
    assert drift.attrs["units"] == "m" and ds["rate_translation_x"].attrs["units"] == "m/s"
    assert crossings.sizes["time"] >= 3
    np.testing.assert_allclose(drift, 0, rtol=0, atol=1e-12)
    module = figure_script("return_map")
    figures = []
    module.save = lambda fig, out: figures.append(fig)
    module.return_map_figure(path, ds, "unused.png")
    (fig,) = figures
    drift_axes = fig.axes[1]
    assert drift_axes.get_xlabel() == "drift of translation_x per return (m), n"
    assert drift_axes.get_ylabel() == "drift of translation_x per return (m), n + 1"
    module.plt.close(fig)
