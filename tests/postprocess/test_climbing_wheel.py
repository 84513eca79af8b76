"""The climbing odd wheel's terrain study end to end through `oddsweep run`, h5py and its
figure script (configs/climbing_terrain.yaml; docs/physics/climbing-wheel.md). Known answers:
the run succeeds, the wheel crosses the bumps uphill (its centre passes the third crest, 1 m
along the incline), the S1-S2 cycle turns clockwise (kappa_a > 0), the energy balance closes,
and the figure is drawn from the recorded centre and phase."""

import subprocess

import h5py
import numpy as np

from conftest import REPO, run_config


def test_the_terrain_is_crossed_and_drawn(tmp_path_factory, tmp_path):
    results = run_config(tmp_path_factory, "climbing_terrain")
    with h5py.File(results, "r") as f:
        assert (f["status"][...] == 0).all()
        centre = f["series/job_0/centre"][...]
        phase = f["series/job_0/phase"][...]
        assert f["rotation_sense"][0] == -1
        assert abs(f["energy_residual"][0]) < 1e-6 * f["motor_work"][0]
    uphill = np.array([np.cos(np.radians(2.5)), np.sin(np.radians(2.5))])
    assert centre[-1] @ uphill > 1.0
    assert np.all(np.abs(phase) <= np.pi)
    run = subprocess.run(["/usr/bin/python3", str(REPO / "postprocess/figures/climbing_wheel.py"),
                          str(results), "-o", str(tmp_path)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "climbing_terrain_trajectory.png").stat().st_size > 10_000
    assert "rotation sense -1" in run.stdout
