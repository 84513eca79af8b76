"""Fig. 3e's inset end to end (configs/chain_wave.yaml through `oddsweep run`, h5py and its
figure): Eq. (4) integrated by the method of lines. From the dominant travelling branch the
growth and phase rates are the dispersion relation's (docs/physics/continuum.md#time-evolution);
from the paper's second harmonic the ratio of averages passes 0 smoothly and is odd in kappa_a,
while the unweighted <phi'> jumps at 0 like the theory line (continuum.md#the-jump-at-zero)."""

import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, run_config


@pytest.fixture(scope="module")
def wave(tmp_path_factory):
    return run_config(tmp_path_factory, "chain_wave")


def test_the_travelling_branch_is_the_dispersion_relation(wave):
    with h5py.File(wave, "r") as f:
        assert (f["status"][...] == 0).all()
        kappa_a = f["kappa_a"][...]
        growth, dominant_growth = f["growth_rate"][1], f["dominant_growth_rate"][1]
        rate, dominant_rate = f["phase_rate"][1], f["dominant_phase_rate"][1]
        unweighted = f["unweighted_phase_rate"][1]
        velocity, dominant_velocity = f["phase_velocity"][1], f["dominant_phase_velocity"][1]
    moving = kappa_a != 0  # the closed-form line takes 0 at kappa_a = 0 by convention
    np.testing.assert_allclose(growth, dominant_growth, rtol=0, atol=1e-7)
    np.testing.assert_allclose(rate[moving], dominant_rate[moving], rtol=0, atol=1e-7)
    np.testing.assert_allclose(unweighted[moving], dominant_rate[moving], rtol=0, atol=1e-7)
    np.testing.assert_allclose(velocity[moving], dominant_velocity[moving], rtol=0, atol=1e-8)
    # the growth rate changes sign at the closed-form threshold 8.8307e-3 N m/rad
    assert (np.sign(growth) == np.sign(np.abs(kappa_a) - 8.8307e-3)).all()


def test_from_the_second_harmonic_the_ratio_of_averages_does_not_jump(wave):
    with h5py.File(wave, "r") as f:
        kappa_a = f["kappa_a"][...]
        rate, unweighted = f["phase_rate"][0], f["unweighted_phase_rate"][0]
        dominant = f["dominant_phase_rate"][0]
        growth = f["growth_rate"][0]
    middle = 20
    assert kappa_a[middle] == 0 and abs(rate[middle]) < 1e-12
    # mirror images, to the integration's tolerance (rtol 1e-9)
    np.testing.assert_allclose(rate, -rate[::-1], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(growth, growth[::-1], rtol=1e-8)
    assert (rate[middle + 1:] < 0).all()
    # linear through 0, a small fraction of the dominant mode's rate at the first step
    assert abs(rate[middle + 2] / rate[middle + 1] - 2) < 0.1
    assert abs(rate[middle + 1]) < 0.2 * abs(dominant[middle + 1])
    # the unweighted <phi'> is the dominant mode's on both sides of 0: the jump
    for j in (middle - 1, middle + 1):
        assert abs(unweighted[j] / dominant[j] - 1) < 0.05
    # far above the threshold the partner has died out: both estimators meet the line
    assert abs(rate[-1] / dominant[-1] - 1) < 0.01


def test_the_figure(wave, tmp_path):
    script = REPO / "postprocess" / "figures" / "chain_wave.py"
    run = subprocess.run(["/usr/bin/python3", str(script), str(wave), "-o", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.strip().splitlines()
    png = tmp_path / "chain_wave_inset.png"
    assert lines[0] == str(png) and png.stat().st_size > 10_000
    words = lines[1].split()
    assert lines[1].startswith("travelling branch against the dispersion relation")
    assert float(words[-6]) < 1e-7 and float(words[-2]) < 1e-7
