"""The shear-box studies end to end through `oddsweep run` and h5py: configs/rebound_box.yaml
and its figure, and a calibration (tests/data/studies/box_calibrate.yaml) whose fitted Sigma
the sweep then uses, with the /calibration group of engine/store/store.hpp. The known answer of the
calibration: p_y,out/p_y,in is proportional to Sigma, so the fit is Sigma = 0.6 * 0.42 /
(p_y,out/p_y,in of rebound_box at the same kappa_a/kappa)."""

import os
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import oddsweep_binary, REPO, run_config, run_oddsweep


@pytest.fixture(scope="module")
def rebound(tmp_path_factory) -> Path:
    return run_config(tmp_path_factory, "rebound_box")


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory) -> Path:
    return run_oddsweep(REPO / "tests" / "data" / "studies" / "box_calibrate.yaml",
                        tmp_path_factory.mktemp("box") / "box_calibrate.h5", threads=2)


def test_the_passive_box_rebounds_with_sigma_and_the_ratios_are_symmetric(rebound):
    with h5py.File(rebound, "r") as f:
        x = f["kappa_a_over_kappa"][...]
        px, py = f["px_out_over_py_in"][...], f["py_out_over_py_in"][...]
        assert (f["status"][...] == 0).all()
        assert len(x) >= 41 and x[0] == -1.1 and x[-1] == 1.1
        assert f.attrs["Sigma"] == 0.42 and f.attrs["kappa"] == 20e-3
    middle = len(x) // 2
    assert x[middle] == 0 and abs(py[middle] - 0.42) < 1e-9 and px[middle] == 0
    np.testing.assert_allclose(py, py[::-1], rtol=0, atol=1e-10)
    np.testing.assert_allclose(px, -px[::-1], rtol=0, atol=1e-10)
    assert (np.diff(py[middle:]) > 0).all()  # the rebound grows with |kappa_a|
    # The ring's handedness (studies/shear_box.cpp): p_x has the sign of kappa_a.
    assert (px[middle + 1:] > 0).all() and (px[:middle] < 0).all()


def test_the_figure_draws_both_ratios(rebound, tmp_path):
    script = REPO / "postprocess" / "figures" / "rebound_box.py"
    run = subprocess.run(["/usr/bin/python3", str(script), str(rebound), "-o", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    png = tmp_path / "rebound_box_ratios.png"
    assert run.stdout.strip() == str(png) and png.stat().st_size > 10_000


def test_the_sweep_runs_at_the_calibrated_sigma(rebound, calibrated):
    with h5py.File(rebound, "r") as f:
        at = np.flatnonzero(np.isclose(f["kappa_a_over_kappa"][...], 0.55, rtol=0, atol=1e-12))
        reference = float(f["py_out_over_py_in"][at[0]])
    sigma = 0.6 * 0.42 / reference
    with h5py.File(calibrated, "r") as f:
        c = f["calibration"]
        assert c.attrs["applied"] == 1 and c.attrs["converged"] == 1
        assert c.attrs["bound_active"] == 0 and c.attrs["message"] == ""
        assert c.attrs["algorithm"] == "NLOPT_LN_BOBYQA" and c.attrs["loss"] == "least_squares"
        assert c.attrs["evaluations"] == len(c["history/loss"])
        assert list(c["parameters/name"].asstr()[...]) == ["Sigma"]
        fitted = float(c["parameters/value"][0])
        assert abs(fitted - sigma) < 1e-9
        assert c["parameters/at_bound"][0] == 0
        assert float(c["history/values"][0, 0]) == 0.42  # the start
        assert list(c["targets/observable"].asstr()[...]) == ["py_out_over_py_in"]
        assert c["targets/value"][0] == 0.6 and abs(c["targets/fitted"][0] - 0.6) < 1e-12
        assert c["targets/conditions/kappa_a_over_kappa"][0] == 0.55
        assert c["targets/source"].asstr()[0] == "study line 17, column 7"
        # The values the sweep ran at are the file's root attributes.
        assert f.attrs["Sigma"] == fitted
        x, py = f["kappa_a_over_kappa"][...], f["py_out_over_py_in"][...]
        assert abs(py[list(x).index(0.55)] - 0.6) < 1e-11
        assert abs(py[list(x).index(0.0)] - fitted) < 1e-11


def write_study(folder: Path, bounds: str, apply: str) -> Path:
    text = (REPO / "tests" / "data" / "studies" / "box_calibrate.yaml").read_text()
    text = text.replace("bounds: [0.05, 1], start: 0.42", f"bounds: {bounds}, start: 0.2")
    text = text.replace("apply: true", f"apply: {apply}")
    study = folder / "study.yaml"
    study.write_text(text)
    return study


def test_a_fit_on_its_bound_stops_an_applied_run_before_any_job(tmp_path):
    study = write_study(tmp_path, "[0.05, 0.3]", "true")  # the fit needs Sigma = 0.337
    out = tmp_path / "out.h5"
    run = subprocess.run([str(oddsweep_binary()), "run", str(study), "-o", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 6, run.stderr
    assert ("oddsweep: calibration of study 'box_calibrate' not applied (apply: true): Sigma = "
            "0.3 is on its upper bound 0.3: the best fit may lie beyond it (widen "
            "calibrate.parameters.Sigma.bounds, or check the targets); the sweep was not run"
            in run.stderr)
    assert sorted(os.listdir(tmp_path)) == ["study.yaml"]  # nothing written, no journal


def test_a_fit_on_its_bound_is_a_warning_when_not_applied(tmp_path):
    study = write_study(tmp_path, "[0.05, 0.3]", "false")
    out = tmp_path / "out.h5"
    run = subprocess.run([str(oddsweep_binary()), "run", str(study), "-o", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "oddsweep: warning: calibration: Sigma = 0.3 is on its upper bound 0.3" in run.stderr
    with h5py.File(out, "r") as f:
        c = f["calibration"]
        assert c.attrs["applied"] == 0 and c.attrs["bound_active"] == 1
        assert c["parameters/at_bound"][0] == 1
        assert c.attrs["message"].startswith("Sigma = 0.3 is on its upper bound 0.3")
        assert f.attrs["Sigma"] == 0.42  # the model's default: the sweep ignored the fit
