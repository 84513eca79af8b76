"""The odd-wall figures end to end through `oddsweep run`: the tables of
configs/wall_geometry.yaml (every bond a bar of length a, the counts of the 5 x 10 wall), the
cubic calibration map of postprocess/figures/figure_common.py (exact on an exact cubic, odd,
and the same map both figures use), and both figure scripts on small sweeps of the
odd_ratio and wall_impact models with the theory studies of configs/."""

import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import REPO, run_config, run_oddsweep

FIGURES = REPO / "postprocess" / "figures"
sys.path.insert(0, str(FIGURES))

from figure_common import calibration_fit, odd_cubic  # noqa: E402
from postprocess.oddsweep_results import wall_tables  # noqa: E402

SMALL_CALIBRATION = """\
study: odd_ratio_small
model: odd_ratio
parameters:
  steps: 2
sweep:
  kappa_ratio: [-1.0, -0.5, 0.0, 0.5, 1.0]
derived:
  kappa_a: "kappa_ratio * kappa"
"""

SMALL_STEERING = """\
study: steering_small
model: wall_impact
parameters:
  window: 0.4
sweep:
  kappa_a: [-0.022, 0.0, 0.022]
record:
  jobs: [0, 1, 2]
"""


def write_and_run(tmp_path_factory, name: str, text: str):
    directory = tmp_path_factory.mktemp(name)
    study = directory / f"{name}.yaml"
    study.write_text(text)
    return run_oddsweep(study, directory / f"{name}.h5", threads=2)


@pytest.fixture(scope="module")
def geometry(tmp_path_factory):
    return run_config(tmp_path_factory, "wall_geometry")


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    return write_and_run(tmp_path_factory, "odd_ratio_small", SMALL_CALIBRATION)


@pytest.fixture(scope="module")
def steering(tmp_path_factory):
    return write_and_run(tmp_path_factory, "steering_small", SMALL_STEERING)


@pytest.fixture(scope="module")
def theory(tmp_path_factory):
    return {name: run_config(tmp_path_factory, name)
            for name in ("rayleigh_growth", "point_force_field")}


def test_the_tables_draw_a_honeycomb_of_bars(geometry):
    tables = wall_tables(geometry)
    counts = {name: len(next(iter(t.values()))) for name, t in tables.items()}
    assert counts == {"vertices": 126, "bonds": 173, "hinges": 314, "motors": 108,
                      "hexagons": 48}
    v, b = tables["vertices"], tables["bonds"]
    i, j = b["i"].astype(int), b["j"].astype(int)
    np.testing.assert_allclose(np.hypot(v["x"][i] - v["x"][j], v["y"][i] - v["y"][j]), 0.075,
                               rtol=0, atol=1e-12)
    assert int((v["fixed_x"] * v["fixed_y"]).sum()) == 10
    assert sorted(set(tables["motors"]["ring"].astype(int))) == list(range(18))


def test_the_cubic_fit_is_exact_on_a_cubic_and_odd():
    r = np.linspace(-1, 1, 21)
    c1, c3, rms = odd_cubic(r, 0.6 * r - 0.02 * r**3)
    assert abs(c1 - 0.6) < 1e-14 and abs(c3 + 0.02) < 1e-14 and rms < 1e-15
    # An even part is not part of the map: it goes to the residual.
    c1, c3, rms = odd_cubic(r, 0.6 * r + 0.1 * r**2)
    assert abs(c1 - 0.6) < 1e-14 and abs(c3) < 1e-14 and rms > 0.01


def test_the_calibration_of_the_small_sweep(calibration, geometry, tmp_path):
    c1, c3, rms = calibration_fit(str(calibration))
    with h5py.File(calibration, "r") as f:
        nu_o = f["nu_o"][...]
        assert (f["status"][...] == 0).all()
    np.testing.assert_allclose(nu_o, -nu_o[::-1], rtol=1e-6, atol=1e-12)
    # Regression bounds around this wall's cubic, 0.621 r - 0.016 r^3 (configs/odd_ratio.yaml).
    assert 0.6 < c1 < 0.64 and -0.03 < c3 < 0 and rms < 1e-3
    run = subprocess.run(["/usr/bin/python3", str(FIGURES / "odd_ratio.py"), str(calibration),
                          "-o", str(tmp_path), "--geometry", str(geometry)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    for suffix in ("ratios", "moduli", "wall"):
        assert (tmp_path / f"odd_ratio_small_{suffix}.png").stat().st_size > 10_000


def test_the_steering_figures(steering, calibration, geometry, theory, tmp_path):
    with h5py.File(steering, "r") as f:
        alpha, ell = f["alpha"][...], f["ell"][...]
        assert (f["status"][...] == 0).all()
    assert alpha[2] < 0 < alpha[0] and ell[2] < 0 < ell[0]  # kappa_a > 0 steers to -x
    run = subprocess.run(["/usr/bin/python3", str(FIGURES / "steering_nu_o.py"), str(steering),
                          "-o", str(tmp_path), "--calibration", str(calibration),
                          "--geometry", str(geometry), "--rayleigh",
                          str(theory["rayleigh_growth"]), "--point-force",
                          str(theory["point_force_field"])],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    for panel in "bcdefg":
        assert (tmp_path / f"steering_small_fig4{panel}.png").stat().st_size > 10_000
    # The cubic of the small calibration against the impacts' own tangent nu^o.
    difference = float(run.stdout.split("per-job tangent: ")[1].split()[0])
    assert difference < 2e-3


def test_the_steering_figures_refuse_the_calibration_of_another_wall(steering, calibration,
                                                                     tmp_path):
    # nu^o depends on the wall's size (configs/odd_ratio_sizes.yaml): the steering study must
    # use the calibration of the wall it simulates.
    other = tmp_path / "other_wall.h5"
    shutil.copy(calibration, other)
    with h5py.File(other, "r+") as f:
        f.attrs["columns"] = float(f.attrs["columns"]) + 1
    run = subprocess.run(["/usr/bin/python3", str(FIGURES / "steering_nu_o.py"), str(steering),
                          "-o", str(tmp_path), "--calibration", str(other)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 2  # figure_common.run: the input does not fit the figure
    assert "calibrate the wall the study simulates" in run.stderr
