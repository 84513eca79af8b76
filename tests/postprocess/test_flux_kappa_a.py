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
    # the values of docs/physics/ring-and-flux.md#known-answers and the config's header
    np.testing.assert_allclose(py[:, [middle, -1]], [[0.420, 0.677], [0.388, 0.554]], rtol=0,
                               atol=5e-4)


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


# The kappa_a columns of the estimator table in docs/physics/ring-and-flux.md#estimators.
ESTIMATOR_COLUMNS = ("1.1e-3", "2.2e-3", "3.3e-3", "4.4e-3", "6.6e-3", "9.9e-3", "13.2e-3",
                     "22e-3")


def documented_estimator_table():
    """The rows `| v0 | difference in % ... |` of the table under the anchor line
    `<!-- flux estimator table: tests/postprocess/test_flux_kappa_a.py -->`."""
    text = (REPO / "docs" / "physics" / "ring-and-flux.md").read_text(encoding="utf-8")
    anchor = "<!-- flux estimator table: tests/postprocess/test_flux_kappa_a.py -->"
    assert text.count(anchor) == 1
    lines = text.split(anchor)[1].strip().splitlines()
    header = [cell.strip() for cell in lines[0].strip("|").split("|")]
    assert tuple(header[1:]) == ESTIMATOR_COLUMNS, header
    rows = {}
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        rows[float(cells[0])] = [float(cell.rstrip(" %")) for cell in cells[1:]]
    return rows


def test_the_documented_estimator_differences_are_the_sweeps(lattice):
    """Psi by the ratio of averages against the paper's unweighted estimator, Eq. (M17):
    <phi'> = phase_change / window with the same growth factor. Every cell of the documented
    table is this run's value to its printed digit; near kappa_a = 0 the ratio of averages is
    tens of percent smaller (the counter-rotating partner still weighs in), far above the
    threshold the two agree to about 1 %, and at 0.26 m/s the sign of the difference turns."""
    with h5py.File(lattice, "r") as f:
        kappa_a, v0 = f["kappa_a"][...], f["v0"][...]
        flux, growth = f["flux"][...], f["growth_rate"][...]
        unweighted = f["phase_change"][...] / f["window"][...] * np.exp(growth * 1.0)
    difference = 100.0 * (flux / unweighted - 1.0)
    rows = documented_estimator_table()
    assert sorted(rows) == [0.18, 0.26]
    for i, speed in enumerate(v0):
        for column, documented in zip(ESTIMATOR_COLUMNS, rows[speed]):
            j = int(np.argmin(np.abs(kappa_a - float(column))))
            assert abs(kappa_a[j] - float(column)) < 1e-12
            assert round(difference[i, j], 1) == documented, (speed, column, difference[i, j])
            # odd estimators: the mirror image -kappa_a has the same relative difference
            assert abs(difference[i, 40 - j] - difference[i, j]) < 1e-3
    positive = difference[:, 21:]
    assert (positive[0] < 0).all()              # 0.18 m/s: always the smaller |Psi|
    assert (positive[1, :10] < 0).all() and positive[1].max() > 0  # 0.26 m/s: sign turns
    assert (np.diff(positive[:, :6], axis=1) > 0).all()  # |difference| falls off kappa_a = 0


def test_the_jump_at_zero_is_the_unweighted_estimators(lattice, theory):
    """docs/physics/continuum.md#the-jump-at-zero: the continuum line's phase rate tends to
    -+omega_0 Re omega~_+(4 pi) at kappa_a = 0 (a jump), and so does the lattice's unweighted
    <phi'> (at the ring's own frequency); the lattice's ratio of averages goes to 0 linearly."""
    with h5py.File(theory, "r") as f:
        rate, omega = f["phase_rate"][...], f["omega_plus_re"][...]
    assert rate[20] == 0
    np.testing.assert_allclose([rate[19], rate[21]], [4.1107, -4.1107], atol=5e-5)
    np.testing.assert_allclose(omega[20], 4.0998, atol=5e-5)  # the limit from either side
    with h5py.File(lattice, "r") as f:
        ratio = f["phase_rate"][...]
        unweighted = f["phase_change"][...] / f["window"][...]
    for i in range(2):
        assert abs(unweighted[i, 21]) > 0.9 * abs(unweighted[i, 24])
        assert abs(abs(unweighted[i, 21]) / 2.8985 - 1) < 0.1
        assert abs(ratio[i, 21]) < 0.5 * abs(ratio[i, 24])
        np.testing.assert_allclose(unweighted[i, 19], -unweighted[i, 21], rtol=1e-5)
