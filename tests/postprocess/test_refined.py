"""The loader on a refined study (tests/data/studies/block_refine.yaml: a 2 x 5 odd-block grid
in (Q, xi), three levels on the sign of the simulated growth rate): open_refined gives the grid
as open_results does and the refined jobs as one table whose values are the file's, whose
points are new midpoints, and whose growth-rate sign changes only across xi = 1, the odd
block's Hopf threshold at every Q (docs/physics/odd-block.md)."""

import h5py
import numpy as np
import pytest
import xarray as xr

from conftest import REPO
from postprocess.oddsweep_results import open_refined, open_results

STUDY = REPO / "tests" / "data" / "studies" / "block_refine.yaml"


@pytest.fixture(scope="module")
def refined_file(oddsweep_run, tmp_path_factory):
    return oddsweep_run(STUDY, tmp_path_factory.mktemp("refined") / "refined.h5", threads=2)


def test_both_tables_hold_the_values_of_the_file(refined_file):
    grid, refined = open_refined(refined_file)
    with grid, refined, h5py.File(refined_file, "r") as f:
        assert grid.fitted_growth_rate.dims == ("Q", "xi")
        np.testing.assert_array_equal(grid.fitted_growth_rate.values, f["fitted_growth_rate"][...])
        assert refined.fitted_growth_rate.dims == ("refined_job",)
        for name in ("Q", "xi", "job", "level", "fitted_growth_rate", "regime", "status"):
            np.testing.assert_array_equal(refined[name].values, f["refined"][name][...])
        assert set(refined.coords) >= {"Q", "xi", "refined_job"}
        assert refined.xi.attrs["units"] == "1"
        assert refined.fitted_growth_rate.attrs["units"] == "1/s"
        assert (refined.status_name == "ok").all()
        # jobs follow the grid's, levels in order
        assert list(refined.job.values) == list(range(10, 10 + refined.sizes["refined_job"]))
        assert (np.diff(refined.level.values) >= 0).all()
        assert refined.attrs["levels"] == 3 and refined.attrs["ran"] == 1
        assert refined.attrs["stop_reason"] == "depth 3 reached"


def test_refined_points_are_new_and_the_sign_changes_only_at_xi_one(refined_file):
    grid, refined = open_refined(refined_file)
    with grid, refined:
        points = set(zip(refined.Q.values, refined.xi.values))
        assert len(points) == refined.sizes["refined_job"]
        assert not points & {(q, x) for q in grid.Q.values for x in grid.xi.values}
        xi = np.concatenate([np.tile(grid.xi.values, 2), refined.xi.values])
        rate = np.concatenate([grid.fitted_growth_rate.values.ravel(),
                               refined.fitted_growth_rate.values])
        assert (rate[xi < 1] < 0).all() and (rate[xi > 1] > 0).all()
        # the last level's xi step is the grid's / 2^3; the bracket of xi = 1 is one step
        step = (grid.xi.values[1] - grid.xi.values[0]) / 8
        assert xi[rate < 0].max() > 1 - step and xi[rate > 0].min() < 1 + step


def test_the_refined_group_opens_with_xarray_alone(refined_file):
    with xr.open_dataset(refined_file, group="refined", engine="h5netcdf") as ds:
        assert ds.sizes["refined_job"] > 0


def test_a_study_without_refinement_is_refused_with_the_reason(small_results):
    with pytest.raises(KeyError, match="no refined jobs"):
        open_refined(small_results)
    with open_results(small_results) as ds:
        assert "refined_job" not in ds.dims
