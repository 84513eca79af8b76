"""Load oddsweep results files (HDF5, layout in engine/store/store.hpp) into xarray.

A results file is plain HDF5 that also reads as netCDF-4: every swept axis of a product
sweep is a coordinate (an HDF5 dimension scale named as the axis), every stored observable
a float64 variable over those axes (NaN where a job was not run or failed), ``status`` the
CF flag of each job. Zip sweeps (and studies without axes) have one dimension ``job``, with
the axes as coordinates along it. Three lines of h5py are enough::

    import h5py
    with h5py.File("results/block.h5", "r") as f:
        amplitude, kappa_a, gamma = f["amplitude"][...], f["kappa_a"][...], f["Gamma"][...]

(``amplitude[i, j]`` belongs to ``kappa_a[i]`` and ``Gamma[j]``, in the sweep's axis order).
With xarray::

    from postprocess.oddsweep_results import open_results
    ds = open_results("results/block.h5")
    ds.amplitude.sel(Gamma=0.004).plot()          # against kappa_a, labelled with units
    ds.status_name.to_series().value_counts()      # ok / too_many_steps / ...

Only numpy, h5py and xarray (with the h5netcdf engine) are used: the Debian packages that
/usr/bin/python3 sees.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import tempfile

import h5py
import numpy as np
import xarray as xr

__all__ = ["open_results", "open_refined", "open_partial", "read_threshold", "read_orbits",
           "read_branches", "read_lyapunov", "read_return_map", "read_sensitivity",
           "read_series", "study_text", "decode_status",
           "axes_of", "recorded_jobs", "job_parameters", "fixed_parameter",
           "require_observables", "parameter_values", "wall_tables", "open_file", "MissingData"]

_ENGINE = "h5netcdf"
# Root attributes every oddsweep results file has; a file without them is something else. The
# engine's openers check the same list (kRequiredRootAttributes, engine/store/detail/layout.hpp);
# tests/postprocess/test_results.py compares the two.
_REQUIRED_ROOT_ATTRIBUTES = ("study_sha256", "study_text", "job_count", "engine_version", "axes",
                             "observables")


def _check_results_file(path: str | os.PathLike) -> str:
    """The path as a string, after making sure it is an oddsweep results file."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such results file (`oddsweep run STUDY -o FILE` "
                                f"writes one)")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path}: not an HDF5 file")
    with h5py.File(path, "r") as f:
        missing = [name for name in _REQUIRED_ROOT_ATTRIBUTES if name not in f.attrs]
        absent = _missing_shards(f, path) if "virtual_shards" in f.attrs else []
    if missing:
        raise ValueError(f"{path}: an HDF5 file but not an oddsweep results file "
                         f"(no root attribute {missing[0]!r})")
    if absent:
        raise FileNotFoundError(f"{path}: a virtual merge (`oddsweep merge --virtual`) whose "
                                f"shard(s) {', '.join(absent)} (relative to its folder) are "
                                f"missing, where h5py reads their jobs as not run: put them "
                                f"back, or merge the shards again")
    return path


def _missing_shards(f: h5py.File, path: str) -> list[str]:
    """The shard files a virtual merge maps that are not where it names them (relative to its
    own folder, where HDF5 looks first): a virtual dataset reads a missing source as its fill
    values, with no error. A dataset over several axes maps its job order, virtual/<name>."""
    status = f["virtual/status"] if "virtual" in f else f["status"]
    folder = os.path.dirname(os.path.abspath(path))
    return sorted({source.file_name for source in status.virtual_sources()
                   if not os.path.isfile(os.path.join(folder, source.file_name))})


class MissingData(LookupError):
    """A results file lacks what a reader needs (an observable, a fixed parameter, recorded
    series, a group); the message names the file, what is missing and how a study gets it."""

    def __str__(self) -> str:  # LookupError would quote the message
        return str(self.args[0]) if self.args else ""


def _path_of(source: str | os.PathLike | h5py.File) -> str:
    return source.filename if isinstance(source, h5py.File) else os.fspath(source)


def open_file(path: str | os.PathLike) -> h5py.File:
    """A results file opened read-only with h5py, after the check that it is one (the way
    every figure script opens a file it reads as HDF5)."""
    return h5py.File(_check_results_file(path), "r")


def _opened(source: str | os.PathLike | h5py.File):
    """An open h5py.File: `source` itself, or the results file it names (closed on exit)."""
    if isinstance(source, h5py.File):
        return contextlib.nullcontext(source)
    return open_file(source)


def axes_of(f: h5py.File) -> list[str]:
    """The swept axes of an open results file, in sweep order (the root attribute ``axes``:
    names separated by spaces; empty for a study without axes)."""
    return str(f.attrs["axes"]).split()


def decode_status(status: xr.DataArray) -> xr.DataArray:
    """The name of each job's status ("ok", "not_run", ...) from the CF flag attributes.

    Names are shared Python strings (object dtype), 8 bytes per job.
    """
    codes = np.asarray(status.attrs["flag_values"], dtype=np.int64)
    names = np.array(status.attrs["flag_meanings"].split() + ["unknown"], dtype=object)
    order = np.argsort(codes)
    values = np.asarray(status.values, dtype=np.int64)
    position = np.searchsorted(codes[order], values).clip(0, len(codes) - 1)
    index = np.where(codes[order][position] == values, order[position], len(codes))
    return xr.DataArray(names[index], dims=status.dims, coords=status.coords,
                        name="status_name", attrs={"long_name": "job status name"})


def open_results(path: str | os.PathLike) -> xr.Dataset:
    """The per-job datasets of a results file as an xarray Dataset.

    Dimensions are the sweep's axes (product) or ``job`` (zip, no axes); coordinates carry
    ``units`` and ``long_name``; the root attributes (study, model, fixed parameters with
    ``<name>_units``, ``derived:<name>`` expressions, ``constant:<name>`` values, integrator
    settings, versions) are ``ds.attrs``. ``status`` stays the integer flag and
    ``status_name`` holds its decoded name. Data is read lazily; use the Dataset as a context
    manager (or call ``.close()``) to release the file.
    """
    path = _check_results_file(path)
    ds = xr.open_dataset(path, engine=_ENGINE)
    decoded = ds.assign(status_name=decode_status(ds["status"]))
    decoded.set_close(ds.close)  # assign() drops the closer of the file
    return decoded


def open_refined(path: str | os.PathLike) -> tuple[xr.Dataset, xr.Dataset]:
    """The regular grid and the refined jobs of a study with a ``refine:`` block.

    Returns ``(grid, refined)``: ``grid`` is :func:`open_results`; ``refined`` the ``/refined``
    group, one row per refined job along ``refined_job``, with the job's axis values, ``job``
    (its index in the run, after the grid's), ``level`` (1 for the first bisection), every
    observable, ``status`` and ``status_name``. Its attributes say how it was refined
    (observable, criterion, depth, max_jobs, levels, stop_reason) and ``ran`` = 0 when the
    refinement has not run (a shard, a merge of shards: ``oddsweep run STUDY --reuse
    MERGED.h5`` runs it). Both tables together are every job that ran; for example the jobs
    at Q = 0.8 of both::

        grid, refined = open_refined("results/hopf_xi_refine.h5")
        on_grid = grid.fitted_growth_rate.sel(Q=0.8)                          # over xi
        finer = refined.where(refined.Q == 0.8, drop=True).fitted_growth_rate  # over refined_job
    """
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        if "refined" not in f:
            raise KeyError(f"{path}: no refined jobs in this file (the study has no "
                           f"`refine:` block)")
    grid = open_results(path)
    ds = xr.open_dataset(path, engine=_ENGINE, group="refined")
    refined = ds.assign(status_name=decode_status(ds["status"]))
    refined.set_close(ds.close)
    return grid, refined


def read_threshold(path: str | os.PathLike) -> xr.Dataset:
    """The ``/threshold`` group: p* and the crossing mode over the curve axes, loaded.

    Dimensions are the axes other than the searched parameter, or ``point`` (length 1) when
    there are none. Attributes: parameter, criterion, algorithm, note, bracket, xtol, ...
    ``found``, ``hopf`` and ``roundoff_limited`` come back as booleans. Where no crossing was
    found (``message`` says why) what does not exist is NaN: ``value``, ``criterion``, the
    crossing mode (``frequency``, ``period``, ``crossing_speed``, the Hopf values), and the
    bracket where the scan found no sign change; ``evaluations`` is the true count there too.
    A found ``value`` lies in [``bracket_lower``, ``bracket_upper``], at most ``xtol`` wide.
    """
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        if "threshold" not in f:
            raise KeyError(f"{path}: no threshold in this file (the study has no "
                           f"`threshold:` block)")
    with xr.open_dataset(path, engine=_ENGINE, group="threshold") as ds:
        ds = ds.load()
    for flag in ("found", "hopf", "roundoff_limited"):
        ds[flag] = ds[flag].astype(bool)
    return ds


def read_orbits(path: str | os.PathLike) -> xr.Dataset:
    """The ``/orbit`` group: every grid job's periodic orbit, loaded.

    Dimensions are the sweep's (its axes, or ``job``), and ``multiplier`` for the Floquet
    multipliers (descending modulus); ``multipliers`` = ``multiplier_real + 1j *
    multiplier_imag`` is added as a complex variable. ``converged`` and ``multiplier_trivial``
    come back as booleans. ``status`` and ``reason`` say why an orbit did not converge; there
    ``period``, the multipliers and every ``observable_<name>`` (the model's observables on the
    orbit) are NaN. Attributes: the block's settings (transient, max_period, tolerance, ...,
    segments, seed).
    """
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        if "orbit" not in f:
            raise KeyError(f"{path}: no orbits in this file (the study has no `orbit:` block)")
    with xr.open_dataset(path, engine=_ENGINE, group="orbit") as ds:
        ds = ds.load()
    for flag in ("converged", "multiplier_trivial"):
        ds[flag] = ds[flag].astype(bool)
    ds["multipliers"] = ds["multiplier_real"] + 1j * ds["multiplier_imag"]
    return ds


def read_branches(path: str | os.PathLike) -> xr.Dataset:
    """The ``/orbit/branch`` group: the branches of cycles from the threshold's Hopf points
    (dimensions ``branch``, ``branch_point`` and ``multiplier``), loaded."""
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        if "orbit/branch" not in f:
            raise KeyError(f"{path}: no branches in this file (no `orbit.continuation` block)")
    with xr.open_dataset(path, engine=_ENGINE, group="orbit/branch") as ds:
        return ds.load()


def read_lyapunov(path: str | os.PathLike) -> xr.Dataset:
    """The ``/lyapunov`` group: every grid job's largest Lyapunov exponent, loaded.

    Dimensions are the sweep's (its axes, or ``job``), and ``batch`` for the batch estimates
    (``batch_exponent``, ``batch_rate_<symmetry>``). ``exponent`` (1/s) with
    ``exponent_error`` (batch means) and its interval ``exponent_lower`` .. ``exponent_upper``
    at the ``confidence`` attribute; with a ``rate`` attribute the drift ``rate_<symmetry>``
    likewise. ``ok`` comes back as booleans; where it is false, ``reason`` says why and the
    values are NaN. Attributes: the block's settings (transient, duration, renormalise,
    batches, project, section, ...). The return maps: read_return_map.
    """
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        if "lyapunov" not in f:
            raise KeyError(f"{path}: no Lyapunov exponents in this file (the study has no "
                           f"`lyapunov:` block)")
    with xr.open_dataset(path, engine=_ENGINE, group="lyapunov") as ds:
        ds = ds.load()
    ds["ok"] = ds["ok"].astype(bool)
    return ds


def read_return_map(path: str | os.PathLike, job: int) -> xr.Dataset:
    """The return map of one job of the ``/lyapunov`` group: over ``time`` (s, of each crossing
    of the section), ``state`` (time, state_component) and with a rate ``drift_<symmetry>``
    (the coordinate along the symmetry), plus ``return_time``, the time since the crossing
    before (NaN at the first; no crossings: all of them empty): draw x[n + 1] against x[n] of
    any of them."""
    path = _check_results_file(path)
    group = f"lyapunov/section/job_{int(job)}"
    with h5py.File(path, "r") as f:
        if group not in f:
            raise KeyError(f"{path}: no /{group} (no `lyapunov:` block, or no such job)")
    with xr.open_dataset(path, engine=_ENGINE, group=group) as ds:
        ds = ds.load()
    times = ds["time"].values
    ds["return_time"] = ("time", np.concatenate([[np.nan], np.diff(times)])[:times.size])
    ds["return_time"].attrs.update(units="s", long_name="time since the crossing before")
    return ds


def read_sensitivity(path: str | os.PathLike, output: str) -> xr.Dataset:
    """The ``/sensitivity/<output>`` group of a sampling study (moments, quantiles and, for a
    saltelli design, the Sobol' indices with their intervals), loaded."""
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        if f"sensitivity/{output}" not in f:
            raise KeyError(f"{path}: no /sensitivity/{output} (not a sampling study's output)")
    with xr.open_dataset(path, engine=_ENGINE, group=f"sensitivity/{output}") as ds:
        return ds.load()


def read_series(path: str | os.PathLike, job: int) -> xr.Dataset:
    """The recorded series of one job, over ``time`` (s), loaded.

    A series of width w > 1 has a second dimension ``<name>_column`` (0..w-1).
    """
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        recorded = list(f["series"].attrs["jobs"]) if "series" in f else []
    if job not in recorded:
        raise KeyError(f"{path}: job {job} was not recorded (recorded jobs: "
                       f"{', '.join(map(str, recorded)) or 'none'}; see `record:` in the study)")
    with xr.open_dataset(path, engine=_ENGINE, group=f"series/job_{job}") as ds:
        return ds.load()


def recorded_jobs(source: str | os.PathLike | h5py.File) -> list[int]:
    """The jobs whose recorded series the file holds, ascending (empty when none)."""
    with _opened(source) as f:
        if "series" not in f:
            return []
        return sorted(int(name.split("_", 1)[1]) for name in f["series"]
                      if name.startswith("job_"))


def fixed_parameter(source: str | os.PathLike | h5py.File, name: str) -> float:
    """A model parameter that takes one value in the whole study (fixed or left at its
    default: a root attribute with ``<name>_units`` beside it). Raises MissingData when the
    study sweeps or derives it."""
    with _opened(source) as f:
        if name in f.attrs and f"{name}_units" in f.attrs:
            return float(f.attrs[name])
        how = ("swept" if name in axes_of(f) else
               "derived" if f"derived:{name}" in f.attrs else "not a parameter of its model")
        raise MissingData(f"{_path_of(source)}: parameter {name!r} has no single value in "
                          f"study {f.attrs.get('study', '?')!s} (it is {how}); fix it under "
                          f"`parameters:`")


def require_observables(source: str | os.PathLike | h5py.File, names, purpose: str) -> None:
    """Raises MissingData naming every observable of `names` the file does not store, for
    `purpose` (what needs them: a figure)."""
    with _opened(source) as f:
        stored = str(f.attrs["observables"]).split()
        missing = [n for n in names if n not in stored]
        if missing:
            raise MissingData(f"{_path_of(source)}: {purpose} needs the observable"
                              f"{'s' if len(missing) > 1 else ''} {', '.join(missing)}, which "
                              f"study {f.attrs.get('study', '?')!s} does not store (add "
                              f"{'them' if len(missing) > 1 else 'it'} to `observables:`)")


def parameter_values(source: str | os.PathLike | h5py.File, name: str) -> np.ndarray:
    """A parameter's value at every job of the grid, in the shape of the per-job datasets: a
    swept axis (broadcast over the others), a derived coordinate, or a value fixed for the
    study (repeated). Raises MissingData for a name the study does not know."""
    with _opened(source) as f:
        names = axes_of(f)
        zip_sweep = str(f.attrs["combine"]) == "zip" or not names
        shape = (int(f.attrs["job_count"]),) if zip_sweep else tuple(len(f[n]) for n in names)
        if name in names and not zip_sweep:
            axis = names.index(name)
            along = [1] * len(shape)
            along[axis] = shape[axis]
            return np.broadcast_to(f[name][...].reshape(along), shape).copy()
        if name in names or f"derived:{name}" in f.attrs and name in f:
            return f[name][...].reshape(shape)
        if name in f.attrs and (f"{name}_units" in f.attrs):
            return np.full(shape, float(f.attrs[name]))
        if f"constant:{name}" in f.attrs:
            return np.full(shape, float(f.attrs[f"constant:{name}"]))
        raise MissingData(f"{_path_of(source)}: study {f.attrs.get('study', '?')!s} has no "
                          f"parameter {name!r} (neither swept, derived, fixed nor a constant)")


def wall_tables(source: str | os.PathLike | h5py.File) -> dict[str, dict[str, np.ndarray]]:
    """The tables of a results file of the wall_geometry model (configs/wall_geometry.yaml):
    table name (vertices, bonds, hinges, motors, hexagons) -> column -> values."""
    names = ("vertices", "bonds", "hinges", "motors", "hexagons")
    with _opened(source) as f:
        if str(f.attrs.get("model", "")) != "wall_geometry":
            raise MissingData(f"{_path_of(source)}: not a results file of the wall_geometry "
                              f"model (its model is {f.attrs.get('model', '?')!s})")
        table, count = f["table"][...].astype(int), f["count"][...]
        columns = [c for c in f if c not in ("table", "row", "status", "series", "provenance")
                   and isinstance(f[c], h5py.Dataset) and f[c].shape == count.shape]
        return {names[t]: {c: f[c][k, :int(count[k, 0])] for c in columns}
                for k, t in enumerate(table)}


def job_parameters(source: str | os.PathLike | h5py.File, job: int) -> dict[str, float]:
    """Every parameter value one job of the grid ran with, by name: the model's parameters
    (fixed, swept and derived) and the study's pseudo axes. A recorded job carries them on
    its series group; any other job's come from the file's fixed values, its axes and its
    derived coordinates."""
    with _opened(source) as f:
        group = f"series/job_{job}"
        if group in f and "job" in f[group].attrs:
            return {k: float(v) for k, v in f[group].attrs.items() if k != "job"}
        count = int(f.attrs["job_count"])
        if not 0 <= job < count:
            raise MissingData(f"{_path_of(f)}: no job {job} on the grid of {count} jobs")
        values = {k: float(f.attrs[k]) for k in f.attrs
                  if f"{k}_units" in f.attrs and not k.startswith("constant:")}
        names = axes_of(f)
        if str(f.attrs["combine"]) == "zip" or not names:
            position = (job,)
            values.update({n: float(f[n][job]) for n in names})
        else:
            position = np.unravel_index(job, tuple(len(f[n]) for n in names))
            values.update({n: float(f[n][i]) for n, i in zip(names, position)})
        for key in f.attrs:
            if key.startswith("derived:") and key[len("derived:"):] in f:
                name = key[len("derived:"):]
                values[name] = float(f[name][tuple(int(i) for i in position)])
        return values


def study_text(path: str | os.PathLike) -> str:
    """The study file the results came from, verbatim (its SHA-256 is ``study_sha256``)."""
    path = _check_results_file(path)
    with h5py.File(path, "r") as f:
        text = f.attrs["study_text"]
    return text.decode("utf-8") if isinstance(text, bytes) else str(text)


def _oddsweep_binary(binary: str | os.PathLike | None) -> str:
    """The oddsweep executable: `binary`, else $ODDSWEEP_BINARY, else build/oddsweep of the
    checkout this module lies in, else `oddsweep` on the PATH."""
    checkout_build = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                  "build", "oddsweep")
    found = (binary or os.environ.get("ODDSWEEP_BINARY")
             or (checkout_build if os.access(checkout_build, os.X_OK) else None)
             or shutil.which("oddsweep"))
    if not found:
        raise FileNotFoundError("no oddsweep executable: pass binary=, set ODDSWEEP_BINARY, "
                                f"build {checkout_build} or put oddsweep on the PATH")
    return os.fspath(found)


def open_partial(output: str | os.PathLike,
                 binary: str | os.PathLike | None = None) -> xr.Dataset:
    """The finished jobs of a running or interrupted run as the Dataset ``open_results`` gives
    for its final file, loaded: NaN (status ``not_run``) where a job has no result yet.

    ``output`` is the run's results file (``oddsweep run STUDY -o OUTPUT``). Once the run has
    finished (no journal), the final file is read directly, without the executable. While its
    journal ``OUTPUT.journal`` exists, ``oddsweep snapshot OUTPUT -o <temporary file>`` builds
    a results file from the journal as it stands, read-only: it takes no lock and writes
    nothing beside the run, which goes on undisturbed; every value it holds is the one the
    final file will hold. The executable is `binary`, else $ODDSWEEP_BINARY, else
    build/oddsweep of this checkout, else ``oddsweep`` on the PATH. A snapshot has no
    ``/threshold`` or ``/calibration`` (``read_threshold`` needs the final file), and a
    study whose calibration is applied cannot be read before it ends.
    """
    output = os.fspath(output)

    def finished() -> xr.Dataset:
        with open_results(output) as ds:
            return ds.load()

    if not os.path.exists(output + ".journal") and os.path.exists(output):
        return finished()  # read directly: no binary needed
    executable = _oddsweep_binary(binary)
    with tempfile.TemporaryDirectory(prefix="oddsweep-snapshot-") as folder:
        snapshot = os.path.join(folder, "snapshot.h5")
        made = subprocess.run([executable, "snapshot", output, "-o", snapshot, "--quiet"],
                              capture_output=True, text=True)
        if made.returncode != 0:
            # The run may have finished between the look for its journal and the snapshot.
            if not os.path.exists(output + ".journal") and os.path.exists(output):
                return finished()
            raise RuntimeError(f"oddsweep snapshot {output} failed ({made.returncode}): "
                               f"{made.stderr.strip()}")
        with open_results(snapshot) as ds:
            return ds.load()
