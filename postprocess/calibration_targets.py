"""Write the calibration targets of one study from the results of another (a ``data:`` file of
a ``calibrate`` block, configs/README.md "The data file").

Usage::

    /usr/bin/python3 postprocess/calibration_targets.py results/rebound_momenta.h5 \\
        --observable py_out_over_py_in --at kappa_a_over_kappa=0 \\
        -o results/rebound_lattice_targets.csv

writes one target row per job of the results file whose axes take the ``--at`` values (every
other axis is collapsed: its jobs become separate rows of the same conditions). The columns are
the ``--at`` symbols, ``observable``, ``value`` and ``sigma`` (``--sigma``, default 1). With
equal sigmas, a least-squares fit of one parameter that enters an observable linearly then
meets the rows' mean. Failed jobs (status not ok, or a NaN observable) are an error, not a
silently shorter target list.

Used by scripts/demo for configs/rebound_box_lattice.yaml: the shear box with Sigma fitted to
the lattice's own passive rebound at both launch speeds.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import h5py
import numpy as np

try:  # installed (`pip install -e .` in a virtual environment), or already on sys.path
    from postprocess.oddsweep_results import axes_of
except ModuleNotFoundError:  # run as a file from a checkout: the package's parent folder
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from postprocess.oddsweep_results import axes_of


def target_rows(f: h5py.File, observable: str, at: dict[str, float]) -> list[float]:
    """The observable of every ok job whose axes take the ``at`` values, in job order."""
    axes = axes_of(f)
    unknown = [name for name in at if name not in axes]
    if unknown:
        sys.exit(f"{f.filename}: --at {unknown[0]} is not a swept axis (axes: {' '.join(axes)})")
    if observable not in f:
        sys.exit(f"{f.filename}: no observable {observable!r}")
    values, status = f[observable][...], f["status"][...]
    chosen = np.ones(values.shape, dtype=bool)
    for name, value in at.items():
        coordinate = f[name][...]
        matches = np.flatnonzero(np.isclose(coordinate, value, rtol=0, atol=1e-12))
        if len(matches) != 1:
            sys.exit(f"{f.filename}: axis {name} has no value {value:g}")
        mask = np.zeros(len(coordinate), dtype=bool)
        mask[matches[0]] = True
        shape = [1] * values.ndim
        shape[axes.index(name)] = len(coordinate)
        chosen &= mask.reshape(shape)
    if not (status[chosen] == 0).all() or not np.isfinite(values[chosen]).all():
        sys.exit(f"{f.filename}: a job at {at} failed or left {observable} undefined")
    return [float(v) for v in values[chosen]]


def write_targets(results: str | Path, observable: str, at: dict[str, float], sigma: float,
                  output: str | Path) -> None:
    """Writes the data file of target rows (columns: the ``at`` symbols, observable, value,
    sigma) for the jobs of ``results`` at ``at``."""
    with h5py.File(results, "r") as f:
        rows = target_rows(f, observable, at)
        study = f.attrs["study"]
    with open(output, "w", encoding="utf-8") as out:
        out.write(f"# {observable} of study {study} ({results}) at "
                  f"{', '.join(f'{k} = {v:g}' for k, v in at.items())}: one row per job\n")
        out.write(", ".join([*at, "observable", "value", "sigma"]) + "\n")
        for value in rows:
            fields = [repr(v) for v in at.values()] + [observable, repr(value), repr(sigma)]
            out.write(", ".join(fields) + "\n")


# The study of scripts/demo that reads this script's output: its data path, relative to the
# study file's folder (configs/), and the targets it is written from.
BOX_LATTICE_STUDY = Path(__file__).resolve().parent.parent / "configs" / "rebound_box_lattice.yaml"
BOX_LATTICE_DATA = "../results/rebound_lattice_targets.csv"


def box_lattice_study(lattice_results: str | Path, folder: Path) -> Path:
    """configs/rebound_box_lattice.yaml made runnable in ``folder``: the lattice's passive
    rebounds (configs/rebound_momenta.yaml's results at kappa_a = 0) written as its data file
    next to a copy of the study, whose data path then points at it."""
    targets = folder / "rebound_lattice_targets.csv"
    write_targets(lattice_results, "py_out_over_py_in", {"kappa_a_over_kappa": 0.0}, 1.0, targets)
    text = BOX_LATTICE_STUDY.read_text(encoding="utf-8")
    if f"data: {BOX_LATTICE_DATA}" not in text:
        sys.exit(f"{BOX_LATTICE_STUDY}: expected the line 'data: {BOX_LATTICE_DATA}'")
    study = folder / BOX_LATTICE_STUDY.name
    study.write_text(text.replace(BOX_LATTICE_DATA, targets.name), encoding="utf-8")
    return study


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", help="results file (HDF5) of the study that sets the targets")
    parser.add_argument("--observable", required=True, help="observable to take as the target")
    parser.add_argument("--at", action="append", default=[], metavar="AXIS=VALUE",
                        help="select the jobs with this axis value (repeatable); also a column")
    parser.add_argument("--sigma", type=float, default=1.0, help="sigma of every row")
    parser.add_argument("-o", "--output", required=True, help="CSV file to write")
    args = parser.parse_args(argv)
    at = {}
    for item in args.at:
        name, _, value = item.partition("=")
        at[name] = float(value)
    write_targets(args.results, args.observable, at, args.sigma, args.output)
    print(args.output)


if __name__ == "__main__":
    main()
