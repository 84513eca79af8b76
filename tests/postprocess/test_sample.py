"""Sampled studies end to end: the results file's `sample` dimension and /sensitivity group as
xarray opens them, bit-identical whatever the threads, the MPI ranks, the shards merged or a
grown design taken over with --reuse, a killed run resumed, a grid axis crossing the sample,
and a threshold searched per draw against its closed form (the odd block's Hopf threshold
kappa_a = Gamma sqrt(kappa/I))."""

import os
import signal
import subprocess

import h5py
import numpy as np
import pytest
import xarray as xr

from conftest import REPO, assert_same_values, oddsweep_binary
from postprocess.oddsweep_results import open_results

PI = "3.141592653589793"


def ishigami(size: int, method: str = "sobol") -> str:
    law = f"{{uniform: [-{PI}, {PI}]}}"
    return (f"study: ishigami_small\nmodel: ishigami\nsample:\n  method: {method}\n"
            f"  design: saltelli\n  size: {size}\n  seed: 5\n  bootstrap: 40\n"
            f"  inputs:\n    x1: {law}\n    x2: {law}\n    x3: {law}\n")


def oddsweep(*args, check=True) -> subprocess.CompletedProcess:
    run = subprocess.run([str(oddsweep_binary()), *map(str, args)], capture_output=True,
                         text=True, timeout=300)
    if check:
        assert run.returncode == 0, f"oddsweep {args} failed ({run.returncode}):\n{run.stderr}"
    return run


@pytest.fixture
def study(tmp_path):
    def write(text: str, name: str = "study.yaml"):
        path = tmp_path / name
        path.write_text(text)
        return path
    return write


def test_xarray_opens_the_sample_and_the_indices(study, tmp_path):
    out = tmp_path / "i.h5"
    oddsweep("run", study(ishigami(64)), "-o", out, "--threads", "2", "--quiet")
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.f.dims == ("sample",) and ds.sizes["sample"] == 64 * 5
    for name in ("x1", "x2", "x3", "sample_block", "sample_base"):
        assert name in ds.coords
    # every point of a Saltelli design: AB^i is A with input i from B
    block, base = ds.sample_block.values, ds.sample_base.values
    a, b = (block == 0), (block == 1)
    for i, name in enumerate(("x1", "x2", "x3")):
        ab = block == 2 + i
        x = ds[name].values
        assert np.array_equal(x[ab], x[b]) and np.array_equal(base[ab], base[a])
        for other in {"x1", "x2", "x3"} - {name}:
            assert np.array_equal(ds[other].values[ab], ds[other].values[a])
    assert np.all(np.abs(ds.x1.values) < np.pi)
    info = oddsweep("info", out).stdout
    assert "sample:      sobol, saltelli, size 64, seed 5; inputs x1 in [" in info, info
    f = np.sin(ds.x1) + 7 * np.sin(ds.x2) ** 2 + 0.1 * ds.x3 ** 4 * np.sin(ds.x1)
    np.testing.assert_allclose(ds.f.values, f.values, rtol=0, atol=1e-13)

    s = xr.open_dataset(out, group="sensitivity/f", engine="h5netcdf")
    assert s.S1.dims == ("point", "input") and list(s.input_name.values) == ["x1", "x2", "x3"]
    assert np.all(s.S1_low <= s.S1) and np.all(s.S1 <= s.S1_high)
    ab = ds.f.values[(block == 0) | (block == 1)]
    assert s["mean"].values[0] == pytest.approx(ab.mean(), rel=1e-13)
    assert s["std"].values[0] == pytest.approx(ab.std(ddof=1), rel=1e-12)
    np.testing.assert_allclose(s["quantile"].values[0],
                               np.quantile(ab, s.probability.values), rtol=1e-13)


def test_bit_identical_for_threads_ranks_shards_and_a_grown_design(study, tmp_path):
    path = study(ishigami(128))
    one, two = tmp_path / "one.h5", tmp_path / "two.h5"
    oddsweep("run", path, "-o", one, "--threads", "1", "--quiet")
    oddsweep("run", path, "-o", two, "--threads", "2", "--quiet")
    assert_same_values(one, two)

    ranks = tmp_path / "ranks.h5"
    mpirun = subprocess.run(["mpirun", "--oversubscribe", "--allow-run-as-root", "-n", "2",
                             str(oddsweep_binary()), "run", str(path), "-o", str(ranks),
                             "--quiet"], capture_output=True, text=True, timeout=300)
    assert mpirun.returncode == 0, mpirun.stderr
    assert_same_values(one, ranks)

    shards = [tmp_path / f"shard{i}.h5" for i in range(2)]
    for i, shard in enumerate(shards):
        oddsweep("run", path, "-o", shard, "--shard", f"{i}/2", "--quiet")
    with h5py.File(shards[0]) as f:
        assert "sensitivity" not in f  # a shard holds half the sample
    merged = tmp_path / "merged.h5"
    oddsweep("merge", *shards, "-o", merged, "--quiet")
    assert_same_values(one, merged)

    # 64 base points grown to 128: the first 64 (d + 2 = 5 jobs each) are taken over
    small = tmp_path / "small.h5"
    oddsweep("run", study(ishigami(64), "small.yaml"), "-o", small, "--quiet")
    grown = tmp_path / "grown.h5"
    run = oddsweep("run", path, "-o", grown, "--reuse", small)
    assert "reused 320 rows of" in run.stderr and "(320 already done)" in run.stderr
    assert_same_values(one, grown)


def test_a_shard_shows_each_rows_sample_point_and_drawn_inputs(study, tmp_path):
    # Shard 1 of 3 of 16 base points (80 jobs, no grid axis: job = sample point) holds the jobs
    # 1, 4, 7, ...: each row names its sample point and carries that point's drawn inputs and
    # Saltelli matrix and base, the single run's values, and f is the Ishigami function of
    # those inputs.
    path = study(ishigami(16))
    single, shard = tmp_path / "single.h5", tmp_path / "shard1.h5"
    oddsweep("run", path, "-o", single, "--quiet")
    oddsweep("run", path, "-o", shard, "--shard", "1/3", "--quiet")
    with open_results(shard) as rows, open_results(single) as whole:
        assert rows.f.dims == ("job",)
        assert rows.job.values.tolist() == list(range(1, 80, 3))
        for name in ("sample", "x1", "x2", "x3", "sample_block", "sample_base"):
            assert name in rows.coords and rows[name].dims == ("job",), name
        assert rows.sample.values.tolist() == rows.job.values.tolist()
        for name in ("x1", "x2", "x3", "sample_block", "sample_base", "f"):
            assert np.array_equal(rows[name].values, whole[name].values[rows.sample.values]), name
            assert rows[name].dtype == whole[name].dtype, name
        assert rows.x1.attrs["distribution"] == whole.x1.attrs["distribution"]
        f = np.sin(rows.x1) + 7 * np.sin(rows.x2) ** 2 + 0.1 * rows.x3 ** 4 * np.sin(rows.x1)
        np.testing.assert_allclose(rows.f.values, f.values, rtol=0, atol=1e-13)
    info = oddsweep("info", shard).stdout
    assert "sample:      sobol, saltelli, size 16, seed 5; inputs x1 in [" in info, info


def test_a_shard_of_a_grid_crossing_the_sample_names_both(study, tmp_path):
    # 2 grid points x 5 draws (the sample fastest: job = 5 g + s): shard 1 of 3 holds jobs 1, 4,
    # 7, each row with its grid point c0 and its draw, and y = c0 + 2 x1 - x2 at each.
    shard = tmp_path / "shard.h5"
    oddsweep("run", study(
        "study: linear\nmodel: linear_form\nparameters: {c1: 2, c2: -1}\n"
        "sweep:\n  c0: [0, 10]\nsample:\n  method: lhs\n  size: 5\n  seed: 3\n"
        "  bootstrap: 20\n  inputs:\n    x1: {normal: [1, 0.5]}\n    x2: {lognormal: [0, 0.2]}\n"),
        "-o", shard, "--shard", "1/3", "--quiet")
    with open_results(shard) as rows:
        assert rows.job.values.tolist() == [1, 4, 7]
        assert rows.sample.values.tolist() == [1, 4, 2]
        assert rows.c0.values.tolist() == [0.0, 0.0, 10.0]
        assert "sample_block" not in rows  # a plain design
        np.testing.assert_allclose(rows.y.values, rows.c0 + 2 * rows.x1 - rows.x2, rtol=0,
                                   atol=1e-14)


def test_a_killed_sampling_run_resumes_to_the_same_file(study, tmp_path):
    path = study(ishigami(64))
    whole, resumed = tmp_path / "whole.h5", tmp_path / "resumed.h5"
    oddsweep("run", path, "-o", whole, "--quiet")
    killed = subprocess.run([str(oddsweep_binary()), "run", str(path), "-o", str(resumed),
                             "--quiet"], env={**os.environ, "ODDSWEEP_FAULT": "after_records:100"},
                            capture_output=True, text=True, timeout=300)
    assert killed.returncode == -signal.SIGKILL and not resumed.exists()
    run = oddsweep("run", path, "-o", resumed, "--resume")
    assert "(100 already done)" in run.stderr, run.stderr
    assert_same_values(whole, resumed)


def test_a_grid_axis_crosses_the_sample(study, tmp_path):
    out = tmp_path / "linear.h5"
    oddsweep("run", study(
        "study: linear\nmodel: linear_form\nparameters: {c1: 2, c2: -1}\n"
        "sweep:\n  c0: [0, 10]\nsample:\n  method: lhs\n  size: 200\n  seed: 3\n"
        "  bootstrap: 20\n  inputs:\n    x1: {normal: [1, 0.5]}\n    x2: {lognormal: [0, 0.2]}\n"),
        "-o", out, "--quiet")
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.y.dims == ("c0", "sample")
    np.testing.assert_allclose(ds.y.sel(c0=10).values - ds.y.sel(c0=0).values, 10.0, atol=1e-14)
    s = xr.open_dataset(out, group="sensitivity/y", engine="h5netcdf")
    assert s["mean"].dims == ("c0",)
    assert s["mean"].sel(c0=10).item() - s["mean"].sel(c0=0).item() == pytest.approx(10)
    assert "S1" not in s  # a plain design has no indices
    # E y = 2 E x1 - E x2 = 2 - exp(0.02)
    assert s["mean"].sel(c0=0).item() == pytest.approx(2 - np.exp(0.02),
                                                       abs=3 * s.mean_se.sel(c0=0).item())


def test_threshold_per_draw_meets_its_closed_form(study, tmp_path):
    out = tmp_path / "hopf.h5"
    oddsweep("run", study(
        "study: hopf_draws\nmodel: odd_block\nintegrator: {t_end: 0.5}\nobservables: [amplitude]\n"
        "sample:\n  method: halton\n  design: saltelli\n  size: 4\n  seed: 1\n  bootstrap: 20\n"
        "  inputs:\n    kappa: {uniform: [0.04, 0.056]}\n    Gamma: {uniform: [2.4e-3, 3.2e-3]}\n"
        "threshold:\n  parameter: kappa_a\n  bracket: [0.005, 0.04]\n  xtol: 1.0e-12\n"),
        "-o", out, "--quiet")
    ds = xr.open_dataset(out, engine="h5netcdf")
    t = xr.open_dataset(out, group="threshold", engine="h5netcdf")
    assert t.value.dims == ("sample",) and t.sizes["sample"] == 16
    expected = ds.Gamma.values * np.sqrt(ds.kappa.values / 1.125e-3)
    np.testing.assert_allclose(t.value.values, expected, rtol=1e-9)
    s = xr.open_dataset(out, group="sensitivity/threshold", engine="h5netcdf")
    assert s["count"].item() == 8  # the A and B points
    assert s.S1.shape == (1, 2)


def test_validate_refuses_a_law_outside_the_bounds(study):
    run = oddsweep("validate", study(
        "study: bad\nmodel: odd_block\nsample:\n  size: 8\n  seed: 1\n  inputs:\n"
        "    kappa: {normal: [0.048, 0.002]}\n"), check=False)
    assert run.returncode != 0
    assert "study.yaml:7:21: sample.inputs.kappa.normal: normal draws values in (-inf, inf), " \
        "outside the bounds (0, inf) of kappa" in run.stderr


def test_the_ishigami_config_meets_its_known_indices(tmp_path):
    """configs/ishigami_sobol.yaml (N = 2^12): every index within its bootstrap interval."""
    out = tmp_path / "ishigami.h5"
    oddsweep("run", REPO / "configs" / "ishigami_sobol.yaml", "-o", out, "--quiet")
    s = xr.open_dataset(out, group="sensitivity/f", engine="h5netcdf").isel(point=0)
    pi4, pi8 = np.pi ** 4, np.pi ** 8
    v = 49 / 8 + 0.1 * pi4 / 5 + 0.01 * pi8 / 18 + 0.5
    v1, v2, v13 = 0.5 * (1 + 0.1 * pi4 / 5) ** 2, 49 / 8, 8 * 0.01 * pi8 / 225
    first, total = np.array([v1, v2, 0]) / v, np.array([v1 + v13, v2, v13]) / v
    np.testing.assert_allclose(first, [0.3139, 0.4424, 0], atol=5e-5)
    np.testing.assert_allclose(total, [0.5576, 0.4424, 0.2437], atol=5e-5)
    assert np.all(s.S1_low.values <= first) and np.all(first <= s.S1_high.values)
    assert np.all(s.ST_low.values <= total) and np.all(total <= s.ST_high.values)
    assert s["mean"].item() == pytest.approx(3.5, abs=3 * s.mean_se.item())  # E f = a/2
    assert s["std"].item() ** 2 == pytest.approx(v, rel=0.02)
