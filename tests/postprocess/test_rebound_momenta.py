"""The rebound study of Fig. 3f end to end: configs/rebound_momenta.yaml (the ring of 12
hitting a wall, the wall damping calibrated to the paper's passive rebound Sigma = 0.42),
the targets it hands to configs/rebound_box_lattice.yaml (postprocess/calibration_targets.py),
that box with Sigma fitted to the lattice, and the figure with configs/rebound_box.yaml.

Known answers: the fit meets its one target (p_y,out/p_y,in = 0.42 at 0.18 m/s, kappa_a = 0)
to the integrator's precision, inside its bounds, bit-identically on 1 and 2 threads; the
sweep at the fitted damping reproduces that target in its own job; p_y even, p_x odd in
kappa_a to 1e-6; p_x = 0 at kappa_a = 0; every job rebounds; the rebound is enhanced with
|kappa_a| (the paper's claim, Fig. 3f); p_x > 0 for kappa_a > 0 (the paper's mechanism: the
counter-clockwise wave pushes down on the left), in the lattice and in the box (one handedness,
studies/shear_box.cpp). The box fitted to the lattice has Sigma = the
mean of the lattice's two passive rebounds and is the Sigma = 0.42 box scaled by Sigma/0.42."""

import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, run_config, run_oddsweep
from postprocess.calibration_targets import box_lattice_study

FIGURES = REPO / "postprocess" / "figures"


@pytest.fixture(scope="module")
def lattice(tmp_path_factory):
    return run_config(tmp_path_factory, "rebound_momenta")


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    return run_config(tmp_path_factory, "rebound_box")


@pytest.fixture(scope="module")
def box_lattice(lattice, tmp_path_factory):
    """configs/rebound_box_lattice.yaml with its data file written next to a copy of it."""
    folder = tmp_path_factory.mktemp("box_lattice")
    study = box_lattice_study(lattice, folder)
    assert study.name == "rebound_box_lattice.yaml"
    return run_oddsweep(study, folder / "rebound_box_lattice.h5", threads=2)


def test_the_wall_damping_is_calibrated_to_the_passive_rebound(lattice, tmp_path):
    with h5py.File(lattice, "r") as f:
        c = f["calibration"]
        assert c.attrs["applied"] == 1 and c.attrs["converged"] == 1
        assert c.attrs["bound_active"] == 0 and c.attrs["message"] == ""
        assert list(c["parameters/name"].asstr()[...]) == ["contact_damping"]
        damping = float(c["parameters/value"][0])
        assert 1.0 < damping < 20.0 and f.attrs["contact_damping"] == damping
        assert abs(float(c["targets/fitted"][0]) - 0.42) < 1e-8
        # The sweep's own job at the target's conditions reruns the fitted run.
        x, v0 = list(f["kappa_a_over_kappa"][...]), list(f["v0"][...])
        py = f["py_out_over_py_in"][...]
        assert abs(py[v0.index(0.18), x.index(0.0)] - 0.42) < 1e-8
    # Deterministic: the same fit, bit for bit, on one thread.
    again = run_oddsweep(REPO / "configs" / "rebound_momenta.yaml", tmp_path / "one.h5", threads=1)
    with h5py.File(again, "r") as f:
        assert float(f["calibration/parameters/value"][0]) == damping
        np.testing.assert_array_equal(f["py_out_over_py_in"][...], py)


def test_the_lattice_rebound_is_symmetric_enhanced_and_steered_by_kappa_a(lattice):
    with h5py.File(lattice, "r") as f:
        x = f["kappa_a_over_kappa"][...]
        px, py = f["px_out_over_py_in"][...], f["py_out_over_py_in"][...]
        assert list(f["v0"][...]) == [0.18, 0.26] and len(x) == 45
        assert (f["status"][...] == 0).all() and (f["outcome"][...] == 0).all()
        assert (f["max_bond_strain"][...] < 1e-3).all()
    middle = len(x) // 2
    assert x[middle] == 0
    scale = np.abs(py).max()
    np.testing.assert_allclose(py, py[:, ::-1], rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(px, -px[:, ::-1], rtol=0, atol=1e-6 * scale)
    assert (np.abs(px[:, middle]) < 1e-11).all()  # zero up to rounding (test_flux_kappa_a.py)
    # Enhancement: p_y grows monotonically with |kappa_a| over the whole range.
    assert (np.diff(py[:, middle:], axis=1) > 0).all()
    np.testing.assert_allclose(py[:, middle], [0.42, 0.3878], rtol=0, atol=5e-4)
    # (configs/rebound_momenta.yaml's header: 0.676 and 0.553; 0.5531 since the normal force
    # no longer pulls at lift-off, studies/contact.hpp)
    np.testing.assert_allclose(py[:, -1], [0.676, 0.553], rtol=0, atol=1e-3)
    assert (px[:, middle + 1:] > 0).all()


def test_the_box_fitted_to_the_lattice_is_the_paper_box_rescaled(lattice, box, box_lattice):
    with h5py.File(lattice, "r") as f:
        x = list(f["kappa_a_over_kappa"][...])
        passive = f["py_out_over_py_in"][:, x.index(0.0)]
    with h5py.File(box_lattice, "r") as f:
        sigma = float(f["calibration/parameters/value"][0])
        assert f["calibration"].attrs["converged"] == 1 and f.attrs["Sigma"] == sigma
        fitted_px, fitted_py = f["px_out_over_py_in"][...], f["py_out_over_py_in"][...]
    assert abs(sigma - passive.mean()) < 1e-8
    with h5py.File(box, "r") as f:
        assert f.attrs["Sigma"] == 0.42
        # One handedness: the box's p_x has the lattice's sign at every kappa_a != 0.
        with h5py.File(lattice, "r") as g:
            lattice_px = g["px_out_over_py_in"][...]
        box_px = f["px_out_over_py_in"][...]
        nonzero = np.array(x) != 0
        assert (np.sign(box_px[nonzero]) == np.sign(lattice_px[:, nonzero])).all()
        np.testing.assert_allclose(fitted_py, f["py_out_over_py_in"][...] * sigma / 0.42,
                                   rtol=1e-8, atol=0)
        np.testing.assert_allclose(fitted_px, f["px_out_over_py_in"][...] * sigma / 0.42,
                                   rtol=1e-7, atol=1e-12)


def test_the_figure_draws_the_lattice_and_both_boxes(lattice, box, box_lattice, tmp_path):
    run = subprocess.run(["/usr/bin/python3", str(FIGURES / "rebound_momenta.py"), str(lattice),
                          "--box", str(box), "--box-lattice", str(box_lattice),
                          "-o", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    png = tmp_path / "rebound_momenta_ratios.png"
    assert run.stdout.strip() == str(png) and png.stat().st_size > 20_000


def test_the_wall_damping_is_a_weak_lever(tmp_path):
    """The scan behind configs/rebound_momenta.yaml's header and
    docs/physics/ring-and-flux.md#known-answers: the passive ring's rebound over the wall's
    contact damping c_c = 1..120 N s/m moves by about 1e-3 only, not monotonically (largest
    near 40 N s/m), and crosses the target 0.42 at 0.18 m/s once, inside the fit's bounds."""
    damping = [1, 3, 6.5, 10, 20, 30, 40, 60, 110, 120]
    study = tmp_path / "lever.yaml"
    study.write_text("study: lever\nmodel: ring_impact\nparameters:\n  kappa_a: 0.0\n"
                     "observables: [outcome, py_out_over_py_in]\n"
                     f"sweep:\n  v0: [0.18, 0.26]\n  contact_damping: {damping}\n"
                     "output: lever.h5\n")
    with h5py.File(run_oddsweep(study, tmp_path / "lever.h5", threads=2), "r") as f:
        assert (f["outcome"][...] == 0).all()
        py = f["py_out_over_py_in"][...]
    np.testing.assert_allclose(py.min(axis=1), [0.4193, 0.3861], rtol=0, atol=5e-5)
    np.testing.assert_allclose(py.max(axis=1), [0.4205, 0.3885], rtol=0, atol=5e-5)
    assert (np.argmax(py, axis=1) == damping.index(40)).all()
    crossings = np.flatnonzero(np.diff(np.sign(py[0] - 0.42)))
    assert [(damping[i], damping[i + 1]) for i in crossings] == [(6.5, 10)]
