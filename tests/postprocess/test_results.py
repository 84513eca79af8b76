"""The Python loader on a real results file: dims, coordinates, units, status, threshold and
series of tests/data/results_small.yaml, checked against the study and the odd block's
closed forms (docs/physics/odd-block.md): Re s_+ of I s^2 + Gamma s + kappa - i kappa_a = 0, the
Hopf threshold kappa_a,c = Gamma sqrt(kappa / I) at omega_0 = sqrt(kappa / I), and the limit-cycle
radius tau_max / (Gamma omega_0).
"""

import hashlib
import re
import shutil
import subprocess

import h5py
import numpy as np
import pytest
import xarray as xr

from conftest import REPO, assert_same_values, oddsweep_binary
from postprocess.oddsweep_results import (_REQUIRED_ROOT_ATTRIBUTES, decode_status,
                                          open_results, read_series, read_threshold, study_text)

KAPPA_A = [0.0, 0.01, 0.03]
GAMMA = np.linspace(0.002, 0.004, 2)
OBSERVABLES = ["amplitude", "frequency", "regime", "linear_growth_rate", "linear_frequency"]


@pytest.fixture(scope="module")
def ds(small_results):
    with open_results(small_results) as dataset:
        yield dataset.load()


def test_dimensions_are_the_sweep_axes_with_their_values_and_units(ds):
    for name in OBSERVABLES + ["status", "status_name", "message", "solver_steps", "row_checksum",
                               "rtol", "atol", "max_steps"]:
        assert ds[name].dims == ("kappa_a", "Gamma"), name
    assert dict(ds.sizes) == {"kappa_a": 3, "Gamma": 2}
    assert set(ds.coords) == {"kappa_a", "Gamma"}
    np.testing.assert_array_equal(ds["kappa_a"].values, KAPPA_A)
    np.testing.assert_array_equal(ds["Gamma"].values, GAMMA)
    assert ds["kappa_a"].attrs["units"] == "N m/rad"
    assert ds["Gamma"].attrs["units"] == "N m s/rad"


def test_observables_carry_the_units_of_the_model_table(ds):
    assert set(ds.data_vars) == set(OBSERVABLES) | {"status", "status_name", "message",
                                                    "solver_steps", "row_checksum", "rtol",
                                                    "atol", "max_steps"}
    units = {name: ds[name].attrs["units"] for name in OBSERVABLES}
    assert units == {"amplitude": "rad", "frequency": "rad/s", "regime": "1",
                     "linear_growth_rate": "1/s", "linear_frequency": "rad/s"}
    assert ds["amplitude"].dtype == np.float64
    assert ds.attrs["observables"].split() == OBSERVABLES


def test_every_job_ran_ok(ds):
    assert ds["status"].dtype == np.int32
    assert (ds["status"] == 0).all()
    assert (ds["status_name"] == "ok").all()
    assert (ds["message"] == "").all()
    assert (ds["solver_steps"] > 0).all()
    # each row records the settings it ran with: here the study's own, as the root says
    assert (ds["rtol"] == ds.attrs["rtol"]).all()
    assert (ds["atol"] == ds.attrs["atol"]).all()
    assert (ds["max_steps"] == ds.attrs["max_steps"]).all()
    meanings = ds["status"].attrs["flag_meanings"].split()
    assert meanings[:2] == ["not_run", "ok"]
    assert list(ds["status"].attrs["flag_values"][:2]) == [-1, 0]


def test_root_attributes_hold_the_fixed_parameters_and_settings(ds):
    assert ds.attrs["study"] == "results_small"
    assert ds.attrs["model"] == "odd_block"
    assert ds.attrs["combine"] == "product"
    assert ds.attrs["tau_max"] == 12e-3 and ds.attrs["tau_max_units"] == "N m"
    assert ds.attrs["kappa"] == 48e-3 and ds.attrs["kappa_units"] == "N m/rad"  # default
    assert "kappa_a" not in ds.attrs and "Gamma" not in ds.attrs  # swept
    assert ds.attrs["t_end"] == 60.0
    assert ds.attrs["method"] == "auto"  # the model's default method (odeint_dopri5 here)
    assert ds.attrs["job_count"] == 6


def test_each_value_sits_at_its_coordinates(ds):
    kappa, inertia = ds.attrs["kappa"], ds.attrs["I"]
    for kappa_a in KAPPA_A:
        for gamma in GAMMA:
            roots = np.roots([inertia, gamma, kappa - 1j * kappa_a])
            leading = roots[np.argmax(roots.real)]
            point = ds.sel(kappa_a=kappa_a, Gamma=gamma)
            np.testing.assert_allclose(float(point["linear_growth_rate"]), leading.real,
                                       rtol=1e-10)
            np.testing.assert_allclose(float(point["linear_frequency"]), abs(leading.imag),
                                       rtol=1e-10, atol=1e-12)


def test_rest_below_and_limit_cycle_above_the_hopf_threshold(ds):
    kappa, inertia, tau_max = ds.attrs["kappa"], ds.attrs["I"], ds.attrs["tau_max"]
    omega0 = np.sqrt(kappa / inertia)
    rest = ds.sel(kappa_a=0.0)  # xi = 0
    assert (rest["regime"] == 0).all()
    assert rest["frequency"].isnull().all()  # NaN at rest
    cycle = ds.sel(kappa_a=0.03, Gamma=0.002)  # xi = 2.3
    assert float(cycle["regime"]) == 1
    np.testing.assert_allclose(float(cycle["amplitude"]), tau_max / (0.002 * omega0), rtol=1e-4)
    np.testing.assert_allclose(float(cycle["frequency"]), omega0, rtol=1e-4)


def test_closing_the_dataset_closes_the_file(small_results):
    def open_files():
        return len(h5py.h5f.get_obj_ids(types=h5py.h5f.OBJ_FILE))

    before = open_files()
    with open_results(small_results) as dataset:
        assert open_files() == before + 1
        assert float(dataset["status"].sum()) == 0
    assert open_files() == before


def test_three_lines_of_h5py_read_the_same_numbers(small_results, ds):
    with h5py.File(small_results, "r") as f:
        amplitude, kappa_a, gamma = f["amplitude"][...], f["kappa_a"][...], f["Gamma"][...]
    np.testing.assert_array_equal(kappa_a, KAPPA_A)
    np.testing.assert_array_equal(gamma, GAMMA)
    np.testing.assert_array_equal(amplitude, ds["amplitude"].values)


def test_threshold_is_the_hopf_point_at_each_gamma(small_results, ds):
    t = read_threshold(small_results)
    assert t.attrs["parameter"] == "kappa_a"
    assert t.attrs["criterion"] == "growth_rate"
    np.testing.assert_array_equal(t.attrs["bracket"], [0.0, 0.1])
    assert t["value"].dims == ("Gamma",)
    np.testing.assert_array_equal(t["Gamma"].values, GAMMA)
    assert t["value"].attrs["units"] == "N m/rad"
    assert t["found"].dtype == bool and t["found"].all()
    assert t["hopf"].all()
    omega0 = np.sqrt(ds.attrs["kappa"] / ds.attrs["I"])
    np.testing.assert_allclose(t["value"].values, GAMMA * omega0, rtol=1e-9)
    np.testing.assert_allclose(t["frequency"].values, omega0, rtol=1e-9)
    np.testing.assert_allclose(t["period"].values, 2 * np.pi / omega0, rtol=1e-9)


def test_recorded_series_start_at_the_initial_state(small_results):
    s = read_series(small_results, 0)  # kappa_a = 0, Gamma = 0.002: decays to rest
    assert s["z"].dims == ("time", "z_column")
    assert s["z"].attrs["units"] == "rad" and s["time"].attrs["units"] == "s"
    assert s["time"].values[0] == 0.0
    np.testing.assert_allclose(np.diff(s["time"].values), 0.02, rtol=1e-9)
    np.testing.assert_array_equal(s["z"].values[0], [0.05, 0.0])  # z0 = 0.05, z0_angle = 0
    assert np.hypot(*s["z"].values[-1]) < 1e-10  # e^(-Gamma t_end / 2I) ~ 1e-23
    with pytest.raises(KeyError, match="recorded jobs: 0, 5"):
        read_series(small_results, 1)


def test_study_text_is_the_study_file_verbatim(small_results, small_study, ds):
    text = study_text(small_results)
    assert text == small_study.read_text(encoding="utf-8")
    # the root's study_sha256 is the study's identity (engine/study/identity.hpp); the raw text's
    # hash is kept with the provenance
    with h5py.File(small_results, "r") as f:
        raw = f["provenance"].attrs["study_text_sha256"]
    raw = raw.decode() if isinstance(raw, bytes) else raw
    assert hashlib.sha256(text.encode("utf-8")).hexdigest() == raw
    assert len(ds.attrs["study_sha256"]) == 64


def test_the_file_names_the_commit_the_binary_was_built_from(small_results):
    # Refreshed at every build (cmake/git_commit.cmake); scripts/test builds just before.
    head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=REPO,
                          capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("not a git checkout: the binary records 'unknown'")
    changes = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                             capture_output=True, text=True, check=True).stdout
    expected = head.stdout.strip() + ("-dirty" if changes else "")
    with h5py.File(small_results, "r") as f:
        assert f.attrs["git_commit"] == expected


def test_a_rerun_on_one_thread_is_the_same_file_but_for_provenance(oddsweep_run, small_study,
                                                                   small_results, tmp_path):
    again = oddsweep_run(small_study, tmp_path / "again.h5", threads=1)
    assert_same_values(small_results, again)
    differs = subprocess.run(["h5diff", str(small_results), str(again)], capture_output=True)
    assert differs.returncode == 1, "the provenance (command line, times) differs"


def test_same_values_sees_one_changed_value_and_a_missing_file(small_results, tmp_path):
    changed = tmp_path / "changed.h5"
    shutil.copyfile(small_results, changed)
    assert_same_values(small_results, changed)
    with h5py.File(changed, "r+") as f:
        amplitude = f["amplitude"]
        first = amplitude[(0,) * amplitude.ndim]
        amplitude[(0,) * amplitude.ndim] = np.nextafter(first, np.inf)  # one ulp
    with pytest.raises(AssertionError, match="/amplitude differs"):
        assert_same_values(small_results, changed)
    with pytest.raises(pytest.fail.Exception, match="cannot open"):
        assert_same_values(tmp_path / "missing.h5", tmp_path / "missing.h5")


def test_read_threshold_of_a_curve_with_a_point_not_found(tmp_path):
    # The odd block's Hopf point kappa_a* = Gamma sqrt(kappa / I) = 6.532 Gamma is in the
    # bracket for Gamma = 0.002 only; the run writes every point and exits 6.
    study = tmp_path / "curve.yaml"
    study.write_text("study: curve\nmodel: odd_block\nsweep:\n  Gamma: [0.002, 0.004]\n"
                     "integrator: {t_end: 1.0}\n"
                     "threshold: {parameter: kappa_a, bracket: [0.01, 0.02], xtol: 1.0e-9}\n")
    out = tmp_path / "curve.h5"
    run = subprocess.run([str(oddsweep_binary()), "run", str(study), "-o", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 6, run.stderr
    assert "Gamma = 0.004: no sign change" in run.stderr
    threshold = read_threshold(out)
    assert threshold.found.values.tolist() == [True, False]
    found, missed = threshold.isel(Gamma=0), threshold.isel(Gamma=1)
    assert float(found.bracket_lower) <= float(found.value) <= float(found.bracket_upper)
    assert float(found.value) == pytest.approx(0.002 * np.sqrt(0.048 / 0.001125), abs=1e-9)
    for name in ("value", "criterion", "bracket_lower", "bracket_upper", "frequency", "period",
                 "crossing_speed"):
        assert np.isnan(float(missed[name])), name
    assert int(missed.evaluations) == 0
    assert "no sign change" in str(missed.message.values)


def test_decode_status_names_every_flag():
    status = xr.DataArray(np.array([[-1, 0], [2, 99]], dtype=np.int32), dims=("a", "b"),
                          attrs={"flag_values": np.array([-1, 0, 1, 2], dtype=np.int32),
                                 "flag_meanings": "not_run ok solver_failure too_many_steps"})
    names = decode_status(status)
    assert names.dims == ("a", "b")
    assert names.values.tolist() == [["not_run", "ok"], ["too_many_steps", "unknown"]]


def test_the_loader_requires_the_root_attributes_the_engine_requires(small_results, tmp_path):
    # The engine's one list, as layout.hpp declares it.
    layout = (REPO / "engine" / "store" / "detail" / "layout.hpp").read_text(encoding="utf-8")
    declared = re.search(r"kRequiredRootAttributes = \{([^}]*)\}", layout)
    assert declared, "layout.hpp no longer declares kRequiredRootAttributes = {...}"
    engine = tuple(re.findall(r'"([^"]*)"', declared.group(1)))
    assert engine == _REQUIRED_ROOT_ATTRIBUTES
    # A results file without any one of them is refused by the loader and by `oddsweep info`,
    # both naming the attribute.
    for name in engine:
        edited = tmp_path / f"without_{name}.h5"
        shutil.copy(small_results, edited)
        with h5py.File(edited, "r+") as f:
            del f.attrs[name]
        refusal = f"an HDF5 file but not an oddsweep results file (no root attribute '{name}')"
        with pytest.raises(ValueError, match=re.escape(refusal)):
            open_results(edited)
        info = subprocess.run([str(oddsweep_binary()), "info", str(edited)], capture_output=True,
                              text=True, timeout=60)
        assert info.returncode != 0 and refusal in info.stderr, info.stderr


def test_other_files_are_refused_with_a_reason(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such results file"):
        open_results(tmp_path / "absent.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(ValueError, match="not an HDF5 file"):
        open_results(tmp_path / "text.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = [1.0]
    with pytest.raises(ValueError, match="not an oddsweep results file"):
        read_threshold(tmp_path / "other.h5")


def test_a_shard_opens_as_its_own_rows_with_their_points(small_study, small_results, tmp_path):
    # Shard 1 of 2 holds jobs 1, 3, 5 of the 3 x 2 grid (row-major over kappa_a, Gamma): its
    # rows along `job`, each with the grid's point and the grid's values of that job.
    shard = tmp_path / "shard1.h5"
    run = subprocess.run([str(oddsweep_binary()), "run", str(small_study), "-o", str(shard),
                          "--shard", "1/2", "--threads", "1", "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    with open_results(shard) as rows, open_results(small_results) as grid:
        assert rows.amplitude.dims == ("job",)
        assert rows.job.values.tolist() == [1, 3, 5]
        assert rows.attrs["shard_index"] == 1 and rows.attrs["shard_count"] == 2
        flat = grid.stack(job=("kappa_a", "Gamma"))
        for row, job in enumerate(rows.job.values):
            assert float(rows.kappa_a[row]) == float(flat.kappa_a[job])
            assert float(rows.Gamma[row]) == float(flat.Gamma[job])
            for name in OBSERVABLES:
                assert np.array_equal(rows[name].values[row], flat[name].values[job],
                                      equal_nan=True), name
        assert rows.status_name.values.tolist() == ["ok"] * 3
