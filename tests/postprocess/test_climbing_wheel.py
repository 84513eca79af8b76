"""The climbing odd wheel's terrain study end to end through `oddsweep run`, h5py and its
figure script (configs/climbing_terrain.yaml; docs/physics/climbing-wheel.md). Known answers:
the run succeeds, the wheel crosses the bumps uphill (its centre passes the third crest, 1 m
along the incline), the S1-S2 cycle turns clockwise (kappa_a > 0), the energy balance closes,
and the figure is drawn from the recorded centre and phase. And the speed figure of
configs/climbing_wheel.yaml, cut to two angles, draws the threshold found and not the one
that is not (NaN)."""

import subprocess

import h5py
import numpy as np

from conftest import REPO, oddsweep_binary, run_config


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


def test_a_threshold_not_found_is_not_drawn(tmp_path):
    # configs/climbing_wheel.yaml at 0 and 7.5 deg with the bracket cut to [0.03, 0.05]: the
    # wheel climbs from 0.0395-0.04 at 0 deg, not below 0.0585 at 7.5 deg (docs/physics/
    # climbing-wheel.md): one threshold found and drawn, the other not found, NaN, not drawn.
    text = (REPO / "configs/climbing_wheel.yaml").read_text()
    for old, new in (("  profile_angle: [0, 2.5, 5, 7.5]", "  profile_angle: [0, 7.5]"),
                     ("  kappa_a: [-0.06, -0.05, -0.04, 0, 0.04, 0.05, 0.06]",
                      "  kappa_a: [0.04, 0.05]"),
                     ("  jobs: [14, 20]", "  jobs: [0]"),
                     ("  bracket: [0.03, 0.07]", "  bracket: [0.03, 0.05]")):
        assert old in text, old
        text = text.replace(old, new)
    study = tmp_path / "climbing_wheel.yaml"
    study.write_text(text)
    results = tmp_path / "cut.h5"
    run = subprocess.run([str(oddsweep_binary()), "run", str(study), "-o", str(results),
                          "--quiet"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 6, run.stderr
    assert "profile_angle = 7.5: no sign change" in run.stderr
    with h5py.File(results, "r") as f:
        assert f["threshold/found"][...].tolist() == [1, 0]
        assert np.isnan(f["threshold/value"][1]) and np.isnan(f["threshold/bracket_lower"][1])
        lower, value, upper = (f[f"threshold/{name}"][0]
                               for name in ("bracket_lower", "value", "bracket_upper"))
    assert 0.038 <= lower <= value <= upper <= 0.040
    figure = subprocess.run(["/usr/bin/python3",
                             str(REPO / "postprocess/figures/climbing_wheel.py"), str(results),
                             "-o", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert figure.returncode == 0, figure.stderr
    assert f"climbing threshold at 0 deg: kappa_a = {value:.4g} N m/rad" in figure.stdout
    assert "7.5 deg: kappa_a" not in figure.stdout, figure.stdout
