"""The odd projectile's flux study end to end through `oddsweep run` and h5py:
configs/flux_kappa_a.yaml (the lattice impacts, 41 x 2 jobs), its continuum companion
configs/flux_theory.yaml, and their figure. Known answers: every impact rebounds; Psi and
p_x are odd, p_y even in kappa_a (mirror-symmetric ring and launch); Psi < 0 for kappa_a > 0,
like the theory line; the free ring's threshold (6.6938e-3 N m/rad) and the continuum's
(2 pi Gamma sqrt(kappa/m)/(N a) = 8.8307e-3) are both in the files and printed side by side."""

import math
import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, run_config

CONTINUUM_THRESHOLD = 2 * math.pi * 4e-3 * math.sqrt(20e-3 / 0.2) / (12 * 0.075)


@pytest.fixture(scope="module")
def lattice(tmp_path_factory):
    return run_config(tmp_path_factory, "flux_kappa_a")


@pytest.fixture(scope="module")
def theory(tmp_path_factory):
    return run_config(tmp_path_factory, "flux_theory")


def test_every_impact_rebounds_and_the_sweep_is_mirror_symmetric(lattice):
    with h5py.File(lattice, "r") as f:
        kappa_a, v0 = f["kappa_a"][...], f["v0"][...]
        assert list(v0) == [0.18, 0.26] and len(kappa_a) == 41
        np.testing.assert_allclose(kappa_a, -kappa_a[::-1], rtol=0, atol=1e-17)
        assert (f["status"][...] == 0).all()
        assert (f["outcome"][...] == 0).all()          # a rebound for every job
        assert (f["self_intersected"][...] == 0).all()
        assert (f["max_bond_strain"][...] < 1e-3).all()
        flux, px, py = f["flux"][...], f["px_out_over_py_in"][...], f["py_out_over_py_in"][...]
    middle = 20
    assert kappa_a[middle] == 0
    # zero up to rounding: the floating-point sums are not mirror-symmetric and the contact
    # amplifies their asymmetry (p_x measured 2e-14 to 9e-12 over the onsets and norms tried)
    assert np.abs(flux[:, middle]).max() < 1e-9 and np.abs(px[:, middle]).max() < 1e-11
    scale = np.abs(flux).max()
    np.testing.assert_allclose(flux, -flux[:, ::-1], rtol=1e-6, atol=1e-6 * scale)
    np.testing.assert_allclose(px, -px[:, ::-1], rtol=1e-6, atol=1e-6 * np.abs(px).max())
    np.testing.assert_allclose(py, py[:, ::-1], rtol=1e-6)
    assert (flux[:, middle + 1:] < 0).all() and (px[:, middle + 1:] > 0).all()
    # The rebound is enhanced by activity (the paper's claim): p_y,out/p_y,in grows
    # monotonically with |kappa_a| at both speeds (measured: 0.420 -> 0.677 at 0.18 m/s,
    # 0.388 -> 0.554 at 0.26 m/s from kappa_a = 0 to 22e-3 N m/rad).
    assert (np.diff(py[:, middle:], axis=1) > 0).all()


def test_thresholds_lattice_beside_continuum(lattice, theory):
    with h5py.File(lattice, "r") as f:
        assert f["threshold/found"][...].all()
        np.testing.assert_allclose(f["threshold/value"][...], 6.693808e-3, rtol=1e-6)
    with h5py.File(theory, "r") as f:
        assert f["threshold/found"][...].all()
        np.testing.assert_allclose(f["threshold/value"][...], CONTINUUM_THRESHOLD, rtol=1e-8)
        np.testing.assert_allclose(f["kappa_a_threshold"][...], CONTINUUM_THRESHOLD, rtol=1e-12)
        flux = f["flux"][...]
    np.testing.assert_allclose(flux, -flux[::-1], rtol=1e-12)
    assert (flux[21:] < 0).all()  # the theory line has the lattice's sign


def test_the_figures_and_the_threshold_table(lattice, theory, tmp_path):
    script = REPO / "postprocess" / "figures" / "flux_kappa_a.py"
    run = subprocess.run(["/usr/bin/python3", str(script), str(lattice), str(theory), "-o",
                          str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.strip().splitlines()
    for suffix, line in zip(("heat_map", "spiral", "flux"), lines):
        png = tmp_path / f"flux_kappa_a_{suffix}.png"
        assert line == str(png) and png.stat().st_size > 10_000
    # The lattice's threshold and the ratio are regression pins; the continuum's is the closed
    # form 2 pi Gamma sqrt(kappa/m) / (N a) (docs/physics/continuum.md#threshold).
    assert "lattice (free ring, q = 2): 6.693808e-03" in lines[3]
    assert "continuum (Eq. (M14)): 8.830745e-03" in lines[3]
    assert "lattice/continuum = 0.7580" in lines[3]
