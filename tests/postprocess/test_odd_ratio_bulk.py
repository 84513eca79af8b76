"""The odd ratio's bulk limit end to end: configs/odd_ratio_sizes.yaml (self-similar walls,
exact tangents) and configs/odd_ratio_bulk.yaml (the periodic cell) through `oddsweep run`,
and their convergence figure (postprocess/figures/odd_ratio_bulk.py).

Known answers: the sliding walls' cubic slope c1 falls monotonically from the 5 x 10 wall's
0.6208 towards the bulk's 0.5765 (the paper's 0.58 lies between the bulk and the largest wall),
their nu falls and their E rises towards the bulk's; the bulk's B = k/(2 sqrt 3) for every
kappa_a (a dilation bends no hinge), its response is isotropic to rounding and K_o = K^o; the
sizes file's walls are 5 x 10 .. 23 x 46 (the figure reads them from the derived
expressions)."""

import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import REPO, run_config

FIGURES = REPO / "postprocess" / "figures"
sys.path.insert(0, str(FIGURES))
from odd_ratio_bulk import convergence, table_lines  # noqa: E402


@pytest.fixture(scope="module")
def sizes(tmp_path_factory):
    return run_config(tmp_path_factory, "odd_ratio_sizes")


@pytest.fixture(scope="module")
def bulk(tmp_path_factory):
    return run_config(tmp_path_factory, "odd_ratio_bulk")


def test_the_bulk_has_its_closed_forms(bulk):
    with h5py.File(bulk, "r") as f:
        assert (f["status"][...] == 0).all()
        np.testing.assert_allclose(f["bulk_modulus"][...], 1e5 / (2 * np.sqrt(3)), rtol=1e-9)
        assert (f["anisotropy"][...] < 1e-13).all()
        np.testing.assert_allclose(f["K_o"][...], f["odd_shear_modulus"][...], rtol=1e-9,
                                   atol=1e-10)  # rounding at kappa_a = 0
        nu_o = f["nu_o"][...]
        np.testing.assert_allclose(nu_o, -nu_o[::-1], rtol=0, atol=1e-12)
        assert abs(nu_o[20]) < 1e-12 and f["kappa_ratio"][20] == 0


def test_the_walls_approach_the_bulk(sizes, bulk):
    with h5py.File(sizes, "r") as s, h5py.File(bulk, "r") as b:
        assert (s["status"][...] == 0).all()
        c = convergence(s, b)
    assert list(c["rows"]) == [5, 11, 17, 23] and list(c["columns"]) == [10, 22, 34, 46]
    assert abs(c["c1"][0] - 0.6208) < 2e-4 and abs(c["bulk"]["c1"] - 0.5765) < 2e-4
    gaps = c["c1"] - c["bulk"]["c1"]
    assert (gaps > 0).all() and (np.diff(gaps) < 0).all()
    assert c["bulk"]["c1"] < 0.58 < c["c1"][-1]  # the paper's slope: between bulk and 23 x 46
    assert (np.diff(c["nu"]) < 0).all() and (c["nu"] > c["bulk"]["nu"]).all()
    assert (np.diff(c["E"]) > 0).all() and (c["E"] < c["bulk"]["E"]).all()
    # The clamped walls' K^o lies between the bulk's two lateral limits.
    assert (c["K_o"] > c["bulk"]["K_o"]).all() and (c["K_o"] < c["bulk"]["K_o_free"]).all()
    assert len(table_lines(c)) == 7


def test_the_figure_draws_the_convergence(sizes, bulk, tmp_path):
    run = subprocess.run(["/usr/bin/python3", str(FIGURES / "odd_ratio_bulk.py"), str(sizes),
                          str(bulk), "-o", str(tmp_path)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    png = tmp_path / "odd_ratio_sizes_convergence.png"
    assert run.stdout.strip() == str(png) and png.stat().st_size > 30_000
