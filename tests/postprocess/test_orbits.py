"""The /orbit group of configs/odd_block_orbit.yaml as xarray opens it (read_orbits), against
the odd block's closed form (docs/physics/odd-block.md#limit-cycle): for xi >= 1 a stable cycle
of period 2 pi sqrt(I/kappa) and radius tau_max/Gamma sqrt(I/kappa) (the observable
`amplitude` on the orbit), one trivial multiplier within 1e-8 of 1; xi = 0.5 not converged,
with its reason, and NaN where nothing exists; the same values on one thread and on two.
"""

import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, assert_same_values, run_oddsweep
from postprocess.oddsweep_results import read_orbits

KAPPA, TAU_MAX, INERTIA, GAMMA = 48.0e-3, 12.0e-3, 1.125e-3, 2.8263343185959745e-3
PERIOD = 2 * np.pi * np.sqrt(INERTIA / KAPPA)
Z_LIM = TAU_MAX / GAMMA * np.sqrt(INERTIA / KAPPA)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("odd_block_orbit")
    study = REPO / "configs" / "odd_block_orbit.yaml"
    one = run_oddsweep(study, folder / "one.h5", threads=1)
    two = run_oddsweep(study, folder / "two.h5", threads=2)
    return one, two


def test_orbits_open_over_the_sweep_and_their_multipliers(results):
    ds = read_orbits(results[0])
    assert ds["period"].dims == ("xi",)
    assert ds["multipliers"].dims == ("xi", "multiplier")
    assert ds.sizes["multiplier"] == 4  # the block's four unknowns
    np.testing.assert_array_equal(ds["xi"].values, [0.5, 1.05, 1.5, 2.0])
    assert ds.attrs["monodromy"] == "sensitivities"
    assert ds.attrs["seed"] == "transient" and ds.attrs["segments"] == 1  # the defaults
    cycles = ds.sel(xi=[1.05, 1.5, 2.0])
    assert cycles["converged"].all()
    np.testing.assert_allclose(cycles["period"], PERIOD, rtol=0, atol=1e-8)
    np.testing.assert_allclose(cycles["observable_amplitude"], Z_LIM, rtol=0, atol=1e-8)
    assert (cycles["stability"] == "stable").all()
    assert (cycles["trivial_deviation"] < 1e-8).all()
    assert (cycles["multiplier_trivial"].sum("multiplier") == 1).all()
    trivial = cycles["multipliers"].where(cycles["multiplier_trivial"])
    np.testing.assert_allclose(np.nanmax(np.abs(trivial.values - 1), axis=1), 0, atol=1e-8)


def test_no_cycle_is_a_row_with_its_reason(results):
    rest = read_orbits(results[0]).sel(xi=0.5)
    assert not rest["converged"]
    assert str(rest["status"].values) != "converged"
    assert str(rest["reason"].values)
    assert np.isnan(rest["period"]) and np.isnan(rest["observable_amplitude"])
    assert np.isnan(rest["multiplier_real"]).all()


def test_the_same_whatever_the_threads(results):
    assert_same_values(*results)


def test_the_recorded_orbit_is_the_circle_of_radius_z_lim(results):
    with h5py.File(results[0], "r") as f:
        z = f["orbit/series/job_2/z"][()]
        time = f["orbit/series/job_2/time"][()]
    np.testing.assert_allclose(np.hypot(z[:, 0], z[:, 1]), Z_LIM, rtol=0, atol=1e-8)
    np.testing.assert_allclose(time[-1], PERIOD, rtol=0, atol=1e-8)
    np.testing.assert_allclose(z[-1], z[0], rtol=0, atol=1e-8)  # one period: closed


def test_figures_of_the_orbits(results, tmp_path):
    run = subprocess.run(["/usr/bin/python3", str(REPO / "postprocess" / "figures" / "orbit.py"),
                          str(results[0]), "-o", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    for suffix in ("multipliers", "orbit"):
        assert (tmp_path / f"odd_block_orbit_{suffix}.png").stat().st_size > 0


HEXAGON_ORBIT = """study: hexagon_orbit_units
model: hexagon_wheel
parameters: {kappa: 48.0e-3, tau_max: 12.0e-3, vertex_mass: 0.2, a: 0.075,
             bond_stiffness: 1.0e5, poke_shape: 0, poke_amplitude: 0.2, poke_angle: 0.5}
constants: {Q: 2.6, inertia_ratio: 0.875}
sweep: {kappa_a: [0.030]}
derived:
  Gamma: "sqrt(inertia_ratio * vertex_mass * a^2 * kappa) / Q"
integrator: {t_end: 1}
orbit:
  transient: 5
  max_period: 2
  symmetries: [translation_x, translation_y, rotation]
  rtol: 1.0e-8
  atol: 1.0e-10
  tolerance: 1.0e-6
"""


def test_a_relative_orbits_shifts_carry_their_symmetrys_unit(tmp_path):
    """configs/hexagon_orbit.yaml's orbit at kappa_a = 30e-3 alone (no branch, looser
    shooting): the shifts per period and the drift rates carry the model's units of their
    symmetries (m and rad, per s for the rates), and the free wheel, started at rest with no
    external force, closes without translating (its momentum stays nil)."""
    path = tmp_path / "hexagon_orbit.yaml"
    path.write_text(HEXAGON_ORBIT)
    out = run_oddsweep(path, tmp_path / "hexagon_orbit.h5", threads=1)
    with h5py.File(out) as f:
        orbit = f["orbit"]
        assert bool(orbit["converged"][0])
        for axis in ("x", "y"):
            assert orbit[f"shift_translation_{axis}"].attrs["units"] == "m"
            assert orbit[f"drift_translation_{axis}"].attrs["units"] == "m/s"
            assert abs(orbit[f"shift_translation_{axis}"][0]) < 1e-9
        assert orbit["shift_rotation"].attrs["units"] == "rad"
        assert orbit["drift_rotation"].attrs["units"] == "rad/s"
