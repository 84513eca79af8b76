"""The paper study's known answers (docs/physics/sensitivity.md#paper-study) on quick variants
of its configs (configs/robustness_hopf_quick.yaml is configs/robustness_hopf.yaml at 32
base points): the wheel's Hopf threshold per draw is c kappa / Q, so the motors' saturation,
the mass and the arm have Sobol' indices 0 and those of kappa and Q are the closed forms of a
product of two uniform laws; the projectile's flux is odd in kappa_a draw by draw, keeps its
sign in every draw, and has the same indices at -kappa_a and +kappa_a."""

import re
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from conftest import REPO
from test_sample import oddsweep

# kappa_a,c Q / kappa of the rigid hexagon: 21.843e-3 * 2.6 / 48e-3 (configs/hexagon_cycle.yaml)
THRESHOLD_RATIO = 21.843e-3 * 2.6 / 48e-3


def quick(tmp_path, config: str, size: int):
    """configs/<config> with `size` base points, run on two threads; the results file."""
    text = (REPO / "configs" / config).read_text()
    text, count = re.subn(r"\n  size: \d+\n", f"\n  size: {size}\n", text)
    assert count == 1
    study = tmp_path / config
    study.write_text(text)
    out = tmp_path / (study.stem + ".h5")
    oddsweep("run", study, "-o", out, "--threads", "2", "--quiet")
    return out


def product_indices(kappa, q):
    """S and ST of y = c kappa / Q for kappa ~ U(kappa), Q ~ U(q), independent."""
    (k1, k2), (q1, q2) = kappa, q
    mean_k, var_k = (k1 + k2) / 2, (k2 - k1) ** 2 / 12
    mean_inv_q = np.log(q2 / q1) / (q2 - q1)
    var_inv_q = 1 / (q1 * q2) - mean_inv_q ** 2
    v_k, v_q = mean_inv_q ** 2 * var_k, mean_k ** 2 * var_inv_q
    v = (var_k + mean_k ** 2) / (q1 * q2) - (mean_k * mean_inv_q) ** 2
    return np.array([v_k / v, v_q / v]), np.array([1 - v_q / v, 1 - v_k / v])


def test_the_wheels_threshold_is_c_kappa_over_q(tmp_path):
    out = tmp_path / "hopf.h5"
    oddsweep("run", REPO / "configs" / "robustness_hopf_quick.yaml", "-o", out, "--threads", "2",
             "--quiet")
    ds = xr.open_dataset(out, engine="h5netcdf")
    t = xr.open_dataset(out, group="threshold", engine="h5netcdf")
    assert bool(t.found.all())
    np.testing.assert_allclose(t.value.values, THRESHOLD_RATIO * ds.kappa.values / ds.Q.values,
                               rtol=1e-5)
    s = xr.open_dataset(out, group="sensitivity/threshold", engine="h5netcdf")
    names = list(s.input_name.values)
    assert names == ["kappa", "Q", "tau_max", "vertex_mass", "a"]
    first, total = s.S1.values[0], s.ST.values[0]
    assert first[2] == 0 and total[2] == 0  # tau_max: not in the linearisation
    assert np.all(np.abs(first[3:]) < 1e-4) and np.all(np.abs(total[3:]) < 1e-6)  # m a^2 cancels
    exact_first, exact_total = product_indices((47.5e-3, 48.5e-3), (2.55, 2.65))
    for i in range(2):
        assert s.S1_low.values[0, i] <= exact_first[i] <= s.S1_high.values[0, i], names[i]
        assert s.ST_low.values[0, i] <= exact_total[i] <= s.ST_high.values[0, i], names[i]
        assert first[i] == pytest.approx(exact_first[i], abs=0.05)
        assert total[i] == pytest.approx(exact_total[i], abs=0.05)
    # the figure and the table of docs/physics/sensitivity.md from it
    figures = tmp_path / "figures"
    run = subprocess.run([sys.executable, str(REPO / "postprocess/figures/robustness.py"),
                          str(out), "-o", str(figures), "--outputs", "threshold"],
                         capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert (figures / "robustness_indices.png").stat().st_size > 10000
    rows = (figures / "robustness_table.md").read_text().splitlines()
    assert len(rows) == 2 + 5 and "| robustness_hopf_quick | threshold |" in rows[2]
    assert "| tau_max | 0.000 [0.000, 0.000] | 0.000 [0.000, 0.000] |" in rows[4]


def test_the_flux_is_odd_draw_by_draw_and_keeps_its_sign(tmp_path):
    out = quick(tmp_path, "robustness_flux.yaml", 4)
    ds = xr.open_dataset(out, engine="h5netcdf")
    plus, minus = ds.sel(kappa_a=9.9e-3), ds.sel(kappa_a=-9.9e-3)
    assert bool((ds.status == 0).all())
    assert np.all(plus.flux.values < 0) and np.all(minus.flux.values > 0)
    np.testing.assert_allclose(minus.flux.values, -plus.flux.values, rtol=1e-6)
    np.testing.assert_allclose(minus.px_out.values, -plus.px_out.values, rtol=1e-6)
    np.testing.assert_allclose(minus.py_out.values, plus.py_out.values, rtol=1e-6)
    for output in ("flux", "px_out", "py_out"):
        s = xr.open_dataset(out, group=f"sensitivity/{output}", engine="h5netcdf")
        for index in ("S1", "ST"):
            np.testing.assert_allclose(s[index].sel(kappa_a=-9.9e-3), s[index].sel(kappa_a=9.9e-3),
                                       rtol=1e-4, atol=1e-6)
        np.testing.assert_allclose(s["std"].sel(kappa_a=-9.9e-3), s["std"].sel(kappa_a=9.9e-3),
                                   rtol=1e-5)


def test_the_steering_study_validates(tmp_path):
    run = oddsweep("validate", REPO / "configs" / "robustness_steering.yaml")
    assert "112 jobs" in run.stdout + run.stderr


def test_the_quick_hopf_variant_is_the_full_study_at_fewer_points():
    """configs/robustness_hopf_quick.yaml, whose known answers the test above asserts, is
    configs/robustness_hopf.yaml but for its name, output and size (and its opening note)."""
    def body(name):
        lines = (REPO / "configs" / name).read_text().splitlines()
        lines = [line for line in lines if not line.startswith("#")]
        return [line for line in lines
                if not line.startswith(("study:", "output:", "  size:"))]
    assert body("robustness_hopf.yaml") == body("robustness_hopf_quick.yaml")
