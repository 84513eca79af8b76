"""Figures of periodic orbits: the ``/orbit`` group of a study with an ``orbit:`` block
(configs/README.md, "orbit"; e.g. configs/hexagon_orbit.yaml, configs/odd_block_orbit.yaml).

Usage::

    /usr/bin/python3 postprocess/figures/orbit.py results/hexagon_orbit.h5 -o results/

writes, named after the study,

``<study>_branch.png``
    (with ``continuation``) the branch diagram: the observable (``--observable``, default
    ``amplitude``) on each branch's cycles against the continued parameter, stable parts
    solid, unstable dashed, dotted where the multipliers were not formed (``multipliers:
    none``), folds marked x, the Hopf point where the branch starts o; the
    per-job orbits as dots.
``<study>_multipliers.png``
    the Floquet multipliers of every converged job's orbit (and every branch point's) in the
    complex plane with the unit circle, the trivial ones hollow.
``<study>_orbit.png``
    (with recorded jobs) the first two-column series of each recorded job over one period of
    its orbit, e.g. (S1, S2) of the wheel or (dtheta1, dtheta2) of the block.
"""

from __future__ import annotations

import numpy as np

from figure_common import figure_parser, parse_arguments, run, save, write_figure
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import open_file, read_branches, read_orbits


# A run's line and label by its stability: "unstable" counts critical in, "" is not computed.
RUN_STYLES = {"stable": ("-", "stable"), "unstable": ("--", "unstable"),
              "": (":", "stability not computed")}


def stability_runs(stability):
    """(start, stop, kind) of the runs of equal kind (RUN_STYLES) along a branch."""
    kinds = [s if s in ("stable", "") else "unstable" for s in stability]
    runs, start = [], 0
    for k in range(1, len(kinds) + 1):
        if k == len(kinds) or kinds[k] != kinds[start]:
            runs.append((start, k, kinds[start]))
            start = k
    return runs


def branch_figure(path, observable, orbits, out):
    b = read_branches(path)
    parameter = str(b.attrs["parameter"])
    name = f"observable_{observable}"
    fig, ax = plt.subplots(figsize=(6, 4))
    for i in range(b.sizes["branch"]):
        count = int(b["points"][i])
        p = b[parameter].values[i, :count]
        y = b[name].values[i, :count]
        stability = [str(s) for s in b["stability"].values[i, :count]]
        labelled = set()
        for start, stop, kind in stability_runs(stability):
            # each run drawn to the next point, so that the line has no gap
            end = min(stop + 1, count)
            style, label = RUN_STYLES[kind]
            ax.plot(p[start:end], y[start:end], style, color=f"C{i}",
                    label=label if i == 0 and kind not in labelled else None)
            labelled.add(kind)
        hopf = float(b[f"hopf_{parameter}"][i])
        ax.plot([hopf], [0.0], "o", color=f"C{i}", mfc="none",
                label="Hopf point" if i == 0 else None)
    if b.sizes.get("bifurcation", 0):
        for k in range(b.sizes["bifurcation"]):
            kind = str(b["bifurcation_kind"].values[k])
            at = float(b[f"bifurcation_{parameter}"].values[k])
            ax.axvline(at, color="gray", lw=0.8, ls=":")
            ax.annotate(kind, (at, ax.get_ylim()[1]), fontsize="small", rotation=90, va="top")
    if orbits is not None and parameter in orbits.dims:
        ax.plot(orbits[parameter], orbits[name], "k.", label="orbit at a job")
    ax.set_xlabel(parameter)
    ax.set_ylabel(f"{observable} on the cycle")
    ax.legend(fontsize="small")
    save(fig, out)


def multiplier_figure(orbits, path, out):
    fig, ax = plt.subplots(figsize=(5, 5.6))
    angle = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(angle), np.sin(angle), color="gray", lw=0.8, label="unit circle")
    mu = orbits["multipliers"].values.reshape(-1, orbits.sizes["multiplier"])
    trivial = orbits["multiplier_trivial"].values.reshape(mu.shape)
    ax.plot(mu[trivial].real, mu[trivial].imag, "o", mfc="none", color="C0", label="trivial")
    ax.plot(mu[~trivial & np.isfinite(mu)].real, mu[~trivial & np.isfinite(mu)].imag, "o",
            color="C1", label="nontrivial (jobs)")
    with open_file(path) as f:
        has_branch = "orbit/branch" in f
    if has_branch:
        b = read_branches(path)
        z = (b["multiplier_real"] + 1j * b["multiplier_imag"]).values.ravel()
        flags = b["multiplier_trivial"].values.ravel().astype(bool)
        keep = np.isfinite(z) & ~flags
        ax.plot(z[keep].real, z[keep].imag, ".", color="C2", ms=3, label="nontrivial (branch)")
    ax.set_aspect("equal")
    ax.set_xlabel("Re $\\mu$")
    ax.set_ylabel("Im $\\mu$")
    # Below the axes: inside, wherever it sat it would cover multipliers of some study.
    ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    save(fig, out)


def recorded_orbits(path):
    """{job: (time, the first two-column series, its name)} of the recorded jobs' orbits."""
    found = {}
    with open_file(path) as f:
        if "orbit/series" not in f:
            return found
        for name, group in f["orbit/series"].items():
            for series, data in group.items():
                if data.ndim == 2 and data.shape[1] == 2:
                    found[int(name.split("_")[1])] = (group["time"][()], data[()], series)
                    break
    return found


def orbit_figure(recorded, orbits, out):
    fig, ax = plt.subplots(figsize=(5, 5))
    dims = [d for d in orbits["period"].dims]
    flat = orbits["period"].stack(job_index=dims) if len(dims) > 1 else orbits["period"]
    for job, (time, values, series) in sorted(recorded.items()):
        point = flat.isel({flat.dims[0]: job})
        where = ", ".join(f"{d} = {float(point[d]):g}" for d in dims if d in point.coords)
        ax.plot(values[:, 0], values[:, 1], label=f"{where}: T = {time[-1]:.6g} s")
        ax.plot(values[:1, 0], values[:1, 1], "k.")
        ax.set_xlabel(f"{series}[0]")
        ax.set_ylabel(f"{series}[1]")
    ax.set_aspect("equal")
    ax.legend(fontsize="small")
    save(fig, out)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of a study with `orbit:`")])
    parser.add_argument("--observable", default="amplitude",
                        help="the observable of the branch diagram (default amplitude)")
    args = parse_arguments(parser, argv)
    with open_file(args.results) as f:
        study = str(f.attrs["study"])
        has_jobs = "orbit/period" in f
        has_branch = "orbit/branch" in f
    orbits = read_orbits(args.results) if has_jobs else None
    if has_branch:
        write_figure(lambda out: branch_figure(args.results, args.observable, orbits, out),
                     args.output, study, "branch")
    if orbits is not None:
        write_figure(lambda out: multiplier_figure(orbits, args.results, out), args.output,
                     study, "multipliers")
        recorded = recorded_orbits(args.results)
        if recorded:
            write_figure(lambda out: orbit_figure(recorded, orbits, out), args.output, study,
                         "orbit")


if __name__ == "__main__":
    run(main)
