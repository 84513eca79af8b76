"""The circular chain's dispersion end to end (configs/circular_chain.yaml through `oddsweep
run`, h5py and its figure): mode n of the lattice ring's linearisation is the closed form of
the ring of N inextensible bonds (docs/physics/ring-and-flux.md#circular-chain), whose motors'
share of omega^2 is 2 (kappa_a/kappa) sin(2 pi n/N), not the Supplementary's printed term;
omega^2 is even, its imaginary part odd in kappa_a; the larger ring is nearer the continuum."""

import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, run_config


@pytest.fixture(scope="module")
def dispersion(tmp_path_factory):
    return run_config(tmp_path_factory, "circular_chain")


def test_the_lattice_modes_are_the_closed_form(dispersion):
    with h5py.File(dispersion, "r") as f:
        assert (f["status"][...] == 0).all()
        N, kappa_a, n = f["N"][...], f["kappa_a"][...], f["n"][...]
        lattice = f["omega2_re"][...] + 1j * f["omega2_im"][...]
        ring = f["ring_omega2_re"][...] + 1j * f["ring_omega2_im"][...]
        circle = f["circle_omega2_re"][...]
        printed = f["printed_omega2_im"][...]
        assert (f["symmetry_residual"][...] < 1e-13).all()
    assert list(N) == [12, 48] and list(kappa_a) == [-9.9e-3, 0, 9.9e-3]
    assert list(n) == [2, 3, 4, 5, 6]
    assert (np.abs(lattice - ring) < 2e-6 * np.abs(ring)).all()
    # mirror images, to the eigensolver's rounding on a matrix of condition k a^2 / kappa ~ 1e6
    np.testing.assert_allclose(lattice.real, lattice.real[:, ::-1], rtol=1e-7)
    rounding = 1e-11 * np.abs(lattice).max()
    np.testing.assert_allclose(lattice.imag, -lattice.imag[:, ::-1], rtol=1e-7, atol=rounding)
    assert (np.abs(lattice.imag[:, 1]) < rounding).all()  # passive: omega^2 real
    rho = lattice.imag[:, 2] / lattice.real[:, 2]
    drive = 2 * 9.9e-3 / 20e-3 * np.sin(2 * np.pi * n[None, :] / N[:, None])
    np.testing.assert_allclose(rho, drive, rtol=1e-5, atol=1e-12)
    # at N = 48, n = 2 the printed odd term is nearly three times the lattice's
    assert round(printed[1, 2, 0] / lattice.imag[1, 2, 0], 2) == 3.06
    # the ring of 48 is closer to the continuum circle than the ring of 12, at every n
    gap = np.abs(lattice.real[:, 1] / circle[:, 1] - 1)
    assert (gap[1] < gap[0]).all() and gap[1].max() < 0.1


def test_the_figure(dispersion, tmp_path):
    script = REPO / "postprocess" / "figures" / "circular_chain.py"
    run = subprocess.run(["/usr/bin/python3", str(script), str(dispersion), "-o",
                          str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.strip().splitlines()
    png = tmp_path / "circular_chain_dispersion.png"
    assert lines[0] == str(png) and png.stat().st_size > 10_000
    for line, N in zip(lines[1:], (12, 48)):
        assert line.startswith(f"N = {N}: lattice against the ring of N's closed form")
        assert float(line.rsplit(" ", 1)[1]) < 2e-6
