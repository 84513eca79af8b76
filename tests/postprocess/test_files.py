"""What a results file says of itself (engine/store/writer.cpp), read as a user reads it:
short labels beside whole descriptions, derived parameters stored per job as coordinates,
units a study gives its constants and pseudo axes, named series columns with the job's
parameters on each recorded series, the solver statistics of failed jobs; and the loader's
helpers the figure scripts share (postprocess/oddsweep_results.py).

The study is the odd block over the drive ratio xi (a pseudo axis) and Gamma, with kappa_a
derived as xi Gamma sqrt(kappa_ref / I) from a constant kappa_ref: the Hopf threshold is at
xi = 1 when kappa_ref = kappa (docs/physics/odd-block.md).
"""

import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, assert_same_values, oddsweep_binary, run_oddsweep
import postprocess.oddsweep_results as results
from postprocess.oddsweep_results import (MissingData, fixed_parameter, job_parameters,
                                          open_partial, open_results, parameter_values,
                                          read_series, recorded_jobs, require_observables)

XI = [0.5, 1.5, 2.0]
GAMMA = [0.002, 0.004]
KAPPA_REF = 0.048  # the odd block's default kappa
DERIVED_STUDY = f"""\
study: derived_files
model: odd_block
description: the drive ratio xi swept, kappa_a derived from it
constants:
  kappa_ref: {KAPPA_REF}
sweep:
  xi: {XI}
  Gamma: {GAMMA}
derived:
  kappa_a: "xi * Gamma * sqrt(kappa_ref / I)"
units:
  kappa_ref: N m/rad
  xi: "1"
integrator:
  t_end: 20.0
observables: [amplitude, regime, linear_growth_rate]
record:
  jobs: [1, 4]
output: derived_files.h5
"""
# The odd block's table (studies/odd_block.cpp): kappa_a's label and doc.
KAPPA_A_LABEL = "odd stiffness kappa^a"
KAPPA_A_DOC = ("odd stiffness of the motor feedback (+: counter-clockwise, Eq. (1)); "
               "xi = kappa_a/Gamma*sqrt(I/kappa)")


@pytest.fixture(scope="module")
def derived(tmp_path_factory):
    folder = tmp_path_factory.mktemp("derived")
    study = folder / "derived.yaml"
    study.write_text(DERIVED_STUDY)
    return study, run_oddsweep(study, folder / "derived.h5", threads=2)


def test_long_names_are_short_labels_and_descriptions_the_whole_doc(small_results):
    with h5py.File(small_results, "r") as f:
        assert f["kappa_a"].attrs["long_name"] == KAPPA_A_LABEL
        assert f["kappa_a"].attrs["description"] == KAPPA_A_DOC
        assert f["amplitude"].attrs["long_name"] == "amplitude |z|"
        assert f["amplitude"].attrs["description"] == (
            "late-time average of |z| over the last window_periods")
        # A doc short enough is its own label; the description is there all the same.
        assert f["linear_frequency"].attrs["long_name"] == "|Im| of that root"
        assert f["linear_frequency"].attrs["description"] == "|Im| of that root"
        labelled = []
        f.visititems(lambda name, obj: labelled.append(name) if isinstance(obj, h5py.Dataset)
                     and "long_name" in obj.attrs else None)
        assert "threshold/hopf" in labelled and "series/job_0/z" in labelled
        for name in labelled:  # the grid's, the threshold's and the series' datasets
            assert len(f[name].attrs["long_name"]) <= 40, (name, f[name].attrs["long_name"])
        assert f["threshold/hopf"].attrs["description"] == (
            "the crossing mode is a complex pair (Hopf bifurcation)")


# A study whose file holds /orbit/branch: the odd block's cycles continued from its Hopf point
# (kappa_a,c = Gamma sqrt(kappa/I) = 0.0185 N m/rad), a few points.
BRANCH_STUDY = """\
study: block_branch
model: odd_block
parameters:
  kappa_a: 0.02
integrator:
  t_end: 5
threshold:
  parameter: kappa_a
  bracket: [0.01, 0.03]
  criterion: growth_rate
orbit:
  transient: 30
  max_period: 3
  jobs: false
  continuation:
    bounds: [0.0, 0.03]
    step: 2.0e-3
    start_amplitude: 0.05
    max_points: 6
output: block_branch.h5
"""
# A results file of each group beside the grid's, each run in a fraction of a second (the grid,
# /series and /threshold are small_results').
GROUP_STUDIES = {"calibration": REPO / "tests/data/studies/box_calibrate.yaml",
                 "orbit": REPO / "configs/odd_block_orbit.yaml",
                 "lyapunov": REPO / "configs/odd_block_lyapunov.yaml",
                 "orbit/branch": None,
                 "sensitivity": REPO / "configs/ishigami_sobol.yaml",
                 "refined": REPO / "configs/hopf_xi_refine.yaml"}


@pytest.fixture(scope="module")
def every_group(tmp_path_factory, small_results):
    folder = tmp_path_factory.mktemp("groups")
    files = {"series": small_results, "threshold": small_results}
    for group, study in GROUP_STUDIES.items():
        if study is None:
            study = folder / "block_branch.yaml"
            study.write_text(BRANCH_STUDY)
        files[group] = run_oddsweep(study, folder / f"{study.stem}.h5", threads=1)
    return files


def test_every_group_labels_its_datasets_with_short_labels(every_group):
    # long_name is what xarray puts on a plot's axis: a label of at most 40 characters, the
    # sentence in `description`, in every group (engine/store/detail/layout.hpp).
    for group, path in every_group.items():
        with h5py.File(path, "r") as f:
            assert group in f, (path, group)
            datasets = []
            f.visititems(lambda name, obj: datasets.append(name)
                         if isinstance(obj, h5py.Dataset) and not name.startswith("provenance")
                         else None)
            inside = [name for name in datasets if name.startswith(group + "/")]
            assert inside, (path, group)
            for name in datasets:
                label = f[name].attrs.get("long_name")
                assert label is not None and 0 < len(label) <= 40, (path, name, label)
    with h5py.File(every_group["calibration"], "r") as f:
        at_bound = f["calibration/parameters/at_bound"].attrs
        assert at_bound["long_name"] == "fit at a bound"
        assert at_bound["description"] == "-1 on the lower bound, +1 on the upper, 0 inside"


def test_derived_parameters_are_coordinates_of_every_job(derived):
    _, path = derived
    with open_results(path) as ds:
        assert "kappa_a" in ds.coords and ds.kappa_a.dims == ("xi", "Gamma")
        inertia = float(ds.attrs["I"])
        want = np.outer(XI, GAMMA) * np.sqrt(KAPPA_REF / inertia)
        np.testing.assert_allclose(ds.kappa_a.values, want, rtol=1e-15, atol=0)
        assert ds.kappa_a.attrs["units"] == "N m/rad"
        assert ds.kappa_a.attrs["long_name"] == KAPPA_A_LABEL
        assert "derived: kappa_a = xi * Gamma * sqrt(kappa_ref / I)" in (
            ds.kappa_a.attrs["description"])
        # kappa_a comes along with the observables: rest below xi = 1, growth above.
        assert (ds.regime.sel(xi=0.5) == 0).all() and (ds.regime.sel(xi=2.0) != 0).all()
        assert (ds.linear_growth_rate.sel(xi=0.5) < 0).all()
        assert (ds.linear_growth_rate.sel(xi=2.0) > 0).all()
    np.testing.assert_array_equal(parameter_values(path, "kappa_a"), want)
    np.testing.assert_array_equal(parameter_values(path, "xi"),
                                  np.broadcast_to(np.array(XI)[:, None], (3, 2)))
    np.testing.assert_array_equal(parameter_values(path, "kappa"), np.full((3, 2), 0.048))


def test_a_study_gives_its_constants_and_pseudo_axes_units(derived):
    _, path = derived
    with h5py.File(path, "r") as f:
        assert f.attrs["constant:kappa_ref_units"] == "N m/rad"
        assert f["xi"].attrs["units"] == "1"
        assert f["xi"].attrs["long_name"] == "pseudo-parameter xi"


def test_units_of_a_model_parameter_or_an_unknown_name_are_refused(tmp_path):
    for entry, why in (("kappa: m", "is a parameter of model 'odd_block', whose unit is the "
                                    "model's (\"N m/rad\")"),
                       ("nothing: m", "is neither a constant nor a pseudo axis")):
        study = tmp_path / "bad_units.yaml"
        study.write_text(DERIVED_STUDY.replace("  xi: \"1\"\n", f"  {entry}\n"))
        refused = subprocess.run([str(oddsweep_binary()), "validate", str(study)],
                                 capture_output=True, text=True)
        assert refused.returncode == 2, refused.stderr
        assert f"{study}:13:3: units.{entry.split(':')[0]}: {why}" in refused.stderr, (
            refused.stderr)


def test_recorded_series_name_their_columns_and_carry_the_job_parameters(derived):
    _, path = derived
    assert recorded_jobs(path) == [1, 4]
    with open_results(path) as ds:
        for job in (1, 4):
            series = read_series(path, job)
            assert list(series.z_column.values) == ["dtheta1", "dtheta2"]
            assert list(series.dz_dt_column.values) == ["dtheta1'", "dtheta2'"]
            assert series.z.attrs["long_name"] == "hinge angles (dtheta1, dtheta2)"
            i, j = np.unravel_index(job, (3, 2))
            p = job_parameters(path, job)
            assert p["xi"] == XI[i] and p["Gamma"] == GAMMA[j]
            assert p["kappa_a"] == float(ds.kappa_a.values[i, j])
            assert p["kappa"] == 0.048 and series.attrs["job"] == job
    # A job without series gets the same from the grid.
    with h5py.File(path, "r") as f:
        recorded = {k: float(v) for k, v in f["series/job_4"].attrs.items() if k != "job"}
    grid = job_parameters(path, 5)
    assert set(grid) == set(recorded)
    assert grid["xi"] == 2.0 and grid["Gamma"] == 0.004


def test_reuse_of_a_file_with_derived_coordinates_is_the_same_file(derived, tmp_path):
    study, path = derived
    again = tmp_path / "again.h5"
    run = subprocess.run([str(oddsweep_binary()), "run", str(study), "-o", str(again),
                          "--reuse", str(path), "--quiet"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert_same_values(path, again)


def test_failed_jobs_keep_their_solver_steps(tmp_path):
    study = tmp_path / "budget.yaml"
    study.write_text(DERIVED_STUDY.replace("  t_end: 20.0\n", "  t_end: 20.0\n  max_steps: 40\n")
                     .replace("record:\n  jobs: [1, 4]\n", ""))
    path = tmp_path / "budget.h5"
    run = subprocess.run([str(oddsweep_binary()), "run", str(study), "-o", str(path), "--quiet"],
                         capture_output=True, text=True)
    assert run.returncode == 1, run.stderr  # some jobs failed; the file is written
    with open_results(path) as ds:
        assert (ds.status_name == "too_many_steps").all()
        assert (ds.solver_steps >= 40).all(), ds.solver_steps.values


def test_fixed_parameter_and_missing_observables_name_what_is_missing(derived):
    _, path = derived
    assert fixed_parameter(path, "kappa") == 0.048
    with pytest.raises(MissingData, match="parameter 'kappa_a' has no single value in study "
                                          "derived_files \\(it is derived\\)"):
        fixed_parameter(path, "kappa_a")
    with pytest.raises(MissingData, match="it is swept"):
        fixed_parameter(path, "Gamma")
    with pytest.raises(MissingData, match="needs the observables frequency, rotation_sense, "
                                          "which study derived_files does not store"):
        require_observables(path, ["amplitude", "frequency", "rotation_sense"], "a figure")


def test_open_partial_reads_a_finished_file_without_the_binary(derived, monkeypatch):
    _, path = derived

    def no_binary(binary):
        raise AssertionError("a finished file needs no executable")

    monkeypatch.setattr(results, "_oddsweep_binary", no_binary)
    read = open_partial(path)
    with open_results(path) as ds:
        np.testing.assert_array_equal(read.amplitude.values, ds.amplitude.values)


def test_the_binary_is_looked_for_in_the_checkouts_build_folder(monkeypatch):
    monkeypatch.delenv("ODDSWEEP_BINARY", raising=False)
    monkeypatch.setattr(results.shutil, "which", lambda name: None)
    # the checkout's build/oddsweep, whether or not this checkout was built there (CI builds
    # in build-ci/): only that path is taken to be an executable
    checkout_build = str(REPO / "build" / "oddsweep")
    monkeypatch.setattr(results.os, "access", lambda path, mode: str(path) == checkout_build)
    assert results._oddsweep_binary(None) == checkout_build
    monkeypatch.setenv("ODDSWEEP_BINARY", "/somewhere/oddsweep")
    assert results._oddsweep_binary(None) == "/somewhere/oddsweep"
    assert results._oddsweep_binary("/given") == "/given"


def test_units_are_not_part_of_the_studys_identity(derived, tmp_path):
    _, path = derived
    study = tmp_path / "other_units.yaml"
    study.write_text(DERIVED_STUDY.replace("kappa_ref: N m/rad", "kappa_ref: mN m/rad"))
    other = run_oddsweep(study, tmp_path / "other.h5", threads=2)
    with h5py.File(path, "r") as a, h5py.File(other, "r") as b:
        assert a.attrs["study_sha256"] == b.attrs["study_sha256"]
        assert b.attrs["constant:kappa_ref_units"] == "mN m/rad"
        np.testing.assert_array_equal(a["amplitude"][...], b["amplitude"][...])
