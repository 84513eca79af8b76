"""Return maps and Lyapunov exponents: the ``/lyapunov`` group of a study with a
``lyapunov:`` block (configs/README.md, "lyapunov"; e.g. configs/odd_block_lyapunov.yaml,
configs/climbing_wheel_lyapunov.yaml).

Usage::

    /usr/bin/python3 postprocess/figures/return_map.py results/odd_block_lyapunov.h5 -o results/

writes, named after the study,

``<study>_return_map.png``
    one row per job: the return time T[n + 1] against T[n] of the successive crossings of the
    section, and with a ``rate`` the drift per return d[n + 1] against d[n] (without one, the
    first state component at the crossing), the drift in its symmetry's unit (the model's
    table: m for a translation in space), each titled with the job's point and its largest
    Lyapunov exponent with its standard error. A fixed point or a finite set of points is a
    (relative) periodic orbit, a closed curve a torus (quasi-periodic), a cloud chaos.
"""

from __future__ import annotations

import numpy as np

from figure_common import figure_parser, parse_arguments, run, save, write_figure
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import open_file, read_lyapunov, read_return_map


def job_points(ds):
    """[(job, "axis = value, ...")] in job order over the sweep's dimensions."""
    dims = [d for d in ds["exponent"].dims]
    flat = ds["exponent"].stack(job_index=dims) if len(dims) > 1 else ds["exponent"]
    out = []
    for job in range(flat.size):
        point = flat.isel({flat.dims[0]: job})
        out.append((job, ", ".join(f"{d} = {float(point[d]):g}" for d in dims
                                   if d in point.coords and d != "job")))
    return out


def return_map_figure(path, ds, out):
    rate = str(ds.attrs.get("rate", ""))
    points = job_points(ds)
    fig, axes = plt.subplots(len(points), 2, figsize=(8, 3.2 * len(points)), squeeze=False)
    flat_exponent = ds["exponent"].values.ravel()
    flat_error = ds["exponent_error"].values.ravel()
    for (job, where), row in zip(points, axes):
        crossings = read_return_map(path, job)
        returns = crossings["return_time"].values[1:]
        if rate:
            drift = crossings[f"drift_{rate}"]
            second = np.diff(drift.values)
            label = f"drift of {rate} per return ({drift.attrs['units']})"
        else:
            second = crossings["state"].values[:, 0]
            label = "state[0] at the crossing"
        title = (f"{where}: $\\lambda_1$ = {flat_exponent[job]:.3g} "
                 f"$\\pm$ {flat_error[job]:.2g} 1/s")
        for ax, values, name in ((row[0], returns, "return time (s)"), (row[1], second, label)):
            ax.plot(values[:-1], values[1:], ".", ms=3)
            ax.set_xlabel(f"{name}, n")
            ax.set_ylabel(f"{name}, n + 1")
        row[0].set_title(title, fontsize="small")
    save(fig, out)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of a study with `lyapunov:`")])
    args = parse_arguments(parser, argv)
    with open_file(args.results) as f:
        study = str(f.attrs["study"])
    ds = read_lyapunov(args.results)
    write_figure(lambda out: return_map_figure(args.results, ds, out), args.output, study,
                 "return_map")


if __name__ == "__main__":
    run(main)
