"""The paper study's known answers (docs/physics/sensitivity.md#paper-study), on quick variants
of its configs (configs/robustness_hopf_quick.yaml is configs/robustness_hopf.yaml at 32
base points) and on the full runs' numbers (docs/physics/sensitivity.json): the wheel's Hopf
threshold per draw is c kappa / Q, so the motors' saturation, the mass and the arm have Sobol'
indices 0 and those of kappa and Q are the closed forms of a product of two uniform laws; the
projectile's flux is odd in kappa_a draw by draw, keeps its sign in every draw, and has the
same indices at -kappa_a and +kappa_a; the wall's steering angle is odd in kappa_a draw by
draw.

The page's results are generated: its block is the rendering of the JSON, the JSON's draws are
what the binary computes now (the first two base points of each study rerun, a Sobol' design
being the prefix of a larger one; every value equal), its statistics are those of its draws,
and what the page says of them holds on them."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from conftest import REPO, figure_script
from test_sample import oddsweep

NUMBERS = REPO / "docs/physics/sensitivity.json"
DOC = REPO / "docs/physics/sensitivity.md"

# kappa_a,c Q / kappa of the rigid hexagon: 21.843e-3 * 2.6 / 48e-3 (configs/hexagon_cycle.yaml)
THRESHOLD_RATIO = 21.843e-3 * 2.6 / 48e-3


def quick(tmp_path, config: str, size: int, *replacements, options=()):
    """configs/<config> with `size` base points (and each (old, new) of `replacements`), run
    on two threads with `options`; the results file."""
    text = (REPO / "configs" / config).read_text()
    text, count = re.subn(r"\n  size: \d+\n", f"\n  size: {size}\n", text)
    assert count == 1
    for old, new in replacements:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    study = tmp_path / config
    study.write_text(text)
    out = tmp_path / (study.stem + ".h5")
    oddsweep("run", study, "-o", out, "--threads", "2", "--quiet", *options)
    return out


@pytest.fixture(scope="module")
def numbers():
    """docs/physics/sensitivity.json by study name."""
    return {s["study"]: s for s in json.loads(NUMBERS.read_text())["studies"]}


def as_array(values) -> np.ndarray:
    """A JSON list (None for NaN) as float64."""
    return np.array(values, dtype=float)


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


# The steering study with kappa_a swept over both signs, two draws (sample points 0 and 7, the A
# points of base points 0 and 1: shard 0 of 7 of 28 jobs, the sample fastest). A shard holds
# its own rows along `job` (jobs 0, 7, 14, 21: both draws at -22e-3, then at +22e-3), with the
# grid's point, the sample point and the drawn inputs of each row.
STEERING_BOTH_SIGNS = (
    ("  kappa_a: 22.0e-3          # N m/rad\n", ""),
    ("observables: [alpha, spin, ell]\n",
     "sweep:\n  kappa_a: [-22.0e-3, 22.0e-3]\nobservables: [alpha, spin, ell]\n"))
STEERING_DRAWS = [0, 7]


@pytest.fixture(scope="module")
def steering(tmp_path_factory):
    return quick(tmp_path_factory.mktemp("steering"), "robustness_steering.yaml", 2,
                 *STEERING_BOTH_SIGNS, options=("--shard", "0/7"))


def steering_rows(path):
    """The shard's rows at kappa_a = +22e-3 and -22e-3, each the two draws in order."""
    ds = xr.open_dataset(path, engine="h5netcdf")
    np.testing.assert_array_equal(ds.job.values, [0, 7, 14, 21])
    plus, minus = ds.where(ds.kappa_a > 0, drop=True), ds.where(ds.kappa_a < 0, drop=True)
    assert plus.sizes["job"] == minus.sizes["job"] == len(STEERING_DRAWS)
    return ds, plus, minus


def test_the_steering_angle_is_odd_in_kappa_a_draw_by_draw(numbers, steering):
    # The wall is mirror symmetric with its motors reversed (docs/physics/odd-wall.md#impact):
    # the impact at -kappa_a is the mirror image of the impact at +kappa_a, draw by draw.
    ds, plus, minus = steering_rows(steering)
    assert bool((ds.status == 0).all())
    assert np.all(plus.alpha.values < 0)
    for odd in ("alpha", "spin", "ell"):
        np.testing.assert_allclose(minus[odd].values, -plus[odd].values, rtol=1e-6)
    # the two draws differ in every input: the symmetry is not that of one draw repeated
    inputs = numbers["robustness_steering"]["inputs"]
    first, second = STEERING_DRAWS
    assert all(as_array(inputs[name])[first] != as_array(inputs[name])[second]
               for name in ("kappa", "Q", "tau_max", "vertex_mass", "a"))


def test_the_quick_hopf_variant_is_the_full_study_at_fewer_points():
    """configs/robustness_hopf_quick.yaml, whose known answers the test above asserts, is
    configs/robustness_hopf.yaml but for its name, output and size (and its opening note)."""
    def body(name):
        lines = (REPO / "configs" / name).read_text().splitlines()
        lines = [line for line in lines if not line.startswith("#")]
        return [line for line in lines
                if not line.startswith(("study:", "output:", "  size:"))]
    assert body("robustness_hopf.yaml") == body("robustness_hopf_quick.yaml")


# ---- the full runs' numbers (docs/physics/sensitivity.json) ---------------------------------

def test_the_page_shows_the_generated_results():
    block = figure_script("robustness").render_results(json.loads(NUMBERS.read_text()))
    assert block in DOC.read_text(), (
        "docs/physics/sensitivity.md's results are not those of sensitivity.json: regenerate "
        "them with `postprocess/figures/robustness.py --table docs/physics/sensitivity.json "
        "--doc docs/physics/sensitivity.md`")


@pytest.mark.parametrize("study, words", [
    ("robustness_hopf", "({size} base points,\n{draws} draws)"),
    ("robustness_flux", "({size} base points, {draws} draws\nat each)"),
    ("robustness_steering", "({size} base points, {draws}\nimpacts;")])
def test_the_numbers_are_of_the_configs_as_they_are(numbers, study, words):
    # The JSON is of the study the config is now (its identity), and the page names its design.
    config = REPO / "configs" / f"{study}.yaml"
    identity = json.loads(oddsweep("validate", "--json", config).stdout)["study_sha256"]
    entry = numbers[study]
    assert entry["study_sha256"] == identity, f"{config} changed since sensitivity.json"
    size = entry["sample"]["size"]
    assert words.format(size=size, draws=size * (2 + len(entry["inputs"]))) in DOC.read_text()


def test_the_wheels_draws_are_what_the_binary_computes(numbers, tmp_path):
    entry = numbers["robustness_hopf"]
    out = quick(tmp_path, "robustness_hopf.yaml", 2)
    t = xr.open_dataset(out, group="threshold", engine="h5netcdf")
    n = t.sizes["sample"]
    np.testing.assert_array_equal(t.value.values,
                                  as_array(entry["outputs"]["threshold"]["draws"])[:n])
    ds = xr.open_dataset(out, engine="h5netcdf")
    for name, values in entry["inputs"].items():
        np.testing.assert_array_equal(ds[name].values, as_array(values)[:n], err_msg=name)


def test_the_fluxs_draws_are_what_the_binary_computes(numbers, tmp_path):
    entry = numbers["robustness_flux"]
    ds = xr.open_dataset(quick(tmp_path, "robustness_flux.yaml", 2), engine="h5netcdf")
    n = ds.sizes["sample"]
    assert list(ds.kappa_a.values) == entry["axes"]["kappa_a"]
    np.testing.assert_array_equal(ds.flux.values,
                                  as_array(entry["outputs"]["flux"]["draws"])[:, :n])
    for name, values in entry["inputs"].items():
        np.testing.assert_array_equal(ds[name].values, as_array(values)[:n], err_msg=name)


def test_the_steering_draws_are_what_the_binary_computes(numbers, steering):
    entry = numbers["robustness_steering"]
    _, plus, _ = steering_rows(steering)
    np.testing.assert_array_equal(plus.alpha.values,
                                  as_array(entry["outputs"]["alpha"]["draws"])[STEERING_DRAWS])


def saltelli(draws: np.ndarray, inputs: int) -> dict:
    """The statistics of docs/physics/sensitivity.md#estimators from one grid point's draws:
    the moments of the finite A and B values, the indices over the base points whose d + 2
    values are all finite."""
    y = draws.reshape(-1, inputs + 2)
    values = y[:, :2].ravel()
    values = values[np.isfinite(values)]
    used = y[np.all(np.isfinite(y), axis=1)]
    a, b = used[:, 0], used[:, 1]
    both = np.concatenate([a, b])
    m, v = both.mean(), both.var(ddof=1)
    return {"count": values.size, "mean": values.mean(), "std": values.std(ddof=1),
            "quantile": np.quantile(values, [0.05, 0.5, 0.95]), "variance": v,
            "S1": [np.mean((b - m) * (used[:, 2 + i] - a)) / v for i in range(inputs)],
            "ST": [np.mean((a - used[:, 2 + i]) ** 2) / (2 * v) for i in range(inputs)]}


@pytest.mark.parametrize("study, output", [("robustness_hopf", "threshold"),
                                           ("robustness_flux", "flux"),
                                           ("robustness_steering", "alpha")])
def test_the_statistics_are_those_of_the_draws(numbers, study, output):
    entry = numbers[study]
    points = entry["outputs"][output]["statistics"]
    draws = as_array(entry["outputs"][output]["draws"]).reshape(len(points), -1)
    for point, values in zip(points, draws):
        assert point["probability"] == [0.05, 0.5, 0.95]
        assert point["input_name"] == list(entry["inputs"])
        want = saltelli(values, len(entry["inputs"]))
        assert point["count"] == want["count"]
        for name in ("mean", "std", "quantile", "variance", "S1", "ST"):
            np.testing.assert_allclose(point[name], want[name], rtol=1e-10, atol=1e-14,
                                       err_msg=name)
        for index in ("S1", "ST"):
            assert np.all(np.array(point[f"{index}_low"]) <= np.array(point[f"{index}_high"]))


def test_the_full_wheel_run_says_what_the_page_says(numbers):
    entry = numbers["robustness_hopf"]
    kappa, q = as_array(entry["inputs"]["kappa"]), as_array(entry["inputs"]["Q"])
    value = as_array(entry["outputs"]["threshold"]["draws"])
    assert not entry["outputs"]["threshold"]["failed"]
    np.testing.assert_allclose(value, THRESHOLD_RATIO * kappa / q, rtol=1e-5)
    ratio = figure_script("robustness").threshold_ratio(entry)
    assert (ratio.max() - ratio.min()) / ratio.mean() < 5e-6
    s = entry["outputs"]["threshold"]["statistics"][0]
    names = s["input_name"]
    first, total = np.array(s["S1"]), np.array(s["ST"])
    tau = names.index("tau_max")
    assert first[tau] == 0 and total[tau] == 0
    for name in ("vertex_mass", "a"):
        assert abs(first[names.index(name)]) < 1e-4 and total[names.index(name)] < 1e-6
    exact_first, exact_total = product_indices((47.5e-3, 48.5e-3), (2.55, 2.65))
    for i, name in enumerate(("kappa", "Q")):
        k = names.index(name)
        assert s["S1_low"][k] <= exact_first[i] <= s["S1_high"][k], name
        assert s["ST_low"][k] <= exact_total[i] <= s["ST_high"][k], name
    # Q explains most of it, kappa the rest; the range straddles the experiments' 22e-3.
    assert first[names.index("Q")] > first[names.index("kappa")]
    assert first[names.index("Q")] + first[names.index("kappa")] == pytest.approx(1, abs=0.02)
    assert s["quantile"][0] < 22e-3 < s["quantile"][-1]


def test_the_full_flux_run_says_what_the_page_says(numbers):
    entry = numbers["robustness_flux"]
    axis = entry["axes"]["kappa_a"]
    assert axis == [-9.9e-3, 9.9e-3]
    minus, plus = as_array(entry["outputs"]["flux"]["draws"])
    failed = entry["outputs"]["flux"]["failed"]
    # A draw fails at both signs or at neither, and every draw that gave a value is mirrored.
    assert {f["sample"] for f in failed if f["at"] == [0]} == {
        f["sample"] for f in failed if f["at"] == [1]}
    np.testing.assert_array_equal(np.isnan(minus), np.isnan(plus))
    assert np.isnan(plus).sum() == len(failed) // 2
    np.testing.assert_allclose(minus, -plus, rtol=1e-6)
    assert np.all(finite(plus) < 0)
    low, high = entry["outputs"]["flux"]["statistics"]
    for name in ("std", "S1", "ST"):
        np.testing.assert_allclose(low[name], high[name], rtol=1e-4, atol=1e-3, err_msg=name)
    names, total = high["input_name"], np.array(high["ST"])
    order = [names[k] for k in np.argsort(-total)]
    assert order[:2] == ["Gamma", "vertex_mass"]
    assert all(total[names.index(n)] < 0.01 for n in ("kappa", "tau_max", "a"))


def test_the_full_steering_run_says_what_the_page_says(numbers):
    entry = numbers["robustness_steering"]
    alpha = as_array(entry["outputs"]["alpha"]["draws"])
    assert not entry["outputs"]["alpha"]["failed"] and np.all(alpha < 0)
    s = entry["outputs"]["alpha"]["statistics"][0]
    names, total = s["input_name"], np.array(s["ST"])
    order = [names[k] for k in np.argsort(-total)]
    assert order[:2] == ["vertex_mass", "tau_max"]
    assert s["S1"][names.index("tau_max")] < 0
    assert all(total[names.index(n)] < 0.02 for n in ("kappa", "Q", "a"))


def finite(values: np.ndarray) -> np.ndarray:
    return values[np.isfinite(values)]
