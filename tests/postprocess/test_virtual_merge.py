"""A virtual merge (`oddsweep merge --virtual`: HDF5 virtual datasets over the shards' rows)
read by h5py and by xarray (the loader's opener, engine h5netcdf) gives what the copying merge
of the same shards gives: every dataset value for value, the same Dataset. Its shards are named
relative to its folder, so it reads from any working directory; a shard moved away is an error
of the loader (h5py alone would read that shard's jobs as not run)."""

import subprocess

import h5py
import numpy as np
import pytest
import xarray as xr

from conftest import dataset_values, oddsweep_binary
from postprocess.oddsweep_results import open_results

# 5 x 61 = 305 jobs in 3 shards: the count divides neither the jobs nor the last axis.
STUDY = """study: virtual_strip
model: point_force
parameters: {E: 1.0, nu: 1.0, nu_o: 0.2, F: 1.0}
sweep:
  r: {linspace: [0.02, 1.0, 5]}
  phi: {linspace: [-1.5, 1.5, 61]}
"""


def oddsweep(*args):
    run = subprocess.run([str(oddsweep_binary()), *map(str, args), "--quiet"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, f"oddsweep {' '.join(map(str, args))}: {run.stderr}"


@pytest.fixture(scope="module")
def merges(tmp_path_factory):
    """(the copying merge, the virtual merge) of one study's 3 shards, in a folder beside the
    shards' own."""
    root = tmp_path_factory.mktemp("virtual")
    study = root / "strip.yaml"
    study.write_text(STUDY)
    (root / "shards").mkdir()
    (root / "merged").mkdir()
    shards = [root / "shards" / f"shard{i}.h5" for i in range(3)]
    for i, shard in enumerate(shards):
        oddsweep("run", study, "-o", shard, "--shard", f"{i}/3", "--threads", "1")
    copied, virtual = root / "merged" / "copied.h5", root / "merged" / "virtual.h5"
    oddsweep("merge", *shards, "-o", copied)
    oddsweep("merge", *shards, "-o", virtual, "--virtual")
    return copied, virtual


def test_h5py_reads_every_dataset_of_the_copying_merge(merges, tmp_path, monkeypatch):
    copied, virtual = merges
    monkeypatch.chdir(tmp_path)  # the shards are found from the file's folder, not the cwd
    with h5py.File(virtual, "r") as f:
        assert f["u_y"].is_virtual and f["status"].is_virtual
        assert f.attrs["virtual_shards"] == 3
        assert [s.file_name for s in f["virtual/status"].virtual_sources()] == [
            f"../shards/shard{i}.h5" for i in range(3)]
    expected = dataset_values(copied)
    got = {name: value for name, value in dataset_values(virtual).items()
           if not name.startswith("virtual/")}
    assert got.keys() == expected.keys()
    differ = [name for name in sorted(got) if got[name] != expected[name]]
    assert not differ, f"/{differ[0]} differs"


def test_xarray_opens_the_same_dataset(merges, tmp_path, monkeypatch):
    copied, virtual = merges
    monkeypatch.chdir(tmp_path)
    with open_results(copied) as a, open_results(virtual) as b:
        a, b = a.load(), b.load()
    assert b.attrs.pop("virtual_shards") == 3  # the one root attribute a merged file lacks
    xr.testing.assert_identical(a, b)  # values, dims, coordinates and every attribute
    assert (b["status_name"] == "ok").all() and np.isfinite(b["u_y"]).all()


def test_the_loader_refuses_a_virtual_merge_whose_shard_moved(merges):
    _, virtual = merges
    shard = virtual.parent.parent / "shards" / "shard2.h5"
    moved = shard.with_suffix(".moved")
    shard.rename(moved)
    try:
        with h5py.File(virtual, "r") as f:  # HDF5 itself reads shard 2's jobs as fill values
            assert (f["status"][()] == -1).sum() == 305 // 3
        with pytest.raises(FileNotFoundError, match=r"shard\(s\) \.\./shards/shard2\.h5"):
            open_results(virtual)
    finally:
        moved.rename(shard)
