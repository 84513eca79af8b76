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

import h5py
import numpy as np


def target_rows(f: h5py.File, observable: str, at: dict[str, float]) -> list[float]:
    """The observable of every ok job whose axes take the ``at`` values, in job order."""
    axes = [a for a in str(f.attrs["axes"]).split() if a]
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
    with h5py.File(args.results, "r") as f:
        rows = target_rows(f, args.observable, at)
        study = f.attrs["study"]
    with open(args.output, "w", encoding="utf-8") as out:
        out.write(f"# {args.observable} of study {study} ({args.results}) at "
                  f"{', '.join(f'{k} = {v:g}' for k, v in at.items())}: one row per job\n")
        out.write(", ".join([*at, "observable", "value", "sigma"]) + "\n")
        for value in rows:
            fields = [repr(v) for v in at.values()] + [args.observable, repr(value),
                                                       repr(args.sigma)]
            out.write(", ".join(fields) + "\n")
    print(args.output)


if __name__ == "__main__":
    main()
