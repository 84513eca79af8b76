"""Figures of the odd block's Hopf bifurcation (configs/hopf_xi.yaml; docs/physics/odd-block.md).

Usage::

    /usr/bin/python3 postprocess/figures/hopf_xi.py results/hopf_xi.h5 -o results/

writes, named after the study,

``<study>_bifurcation.png``
    top: late-time amplitude |z| against the drive ratio xi, coloured by regime (rest, limit
    cycle, transient), with the theory of Eq. (3): 0 for |xi| < 1, and
    z_lim = tau_max/Gamma*sqrt(I/kappa) for |xi| > 1; the located threshold xi* is marked.
    bottom: the growth rate of z = 0, Re s_+ of I s^2 + Gamma s + kappa - i kappa_a = 0 (line)
    against the rate fitted to the simulated linear motion (points).
``<study>_phase_portrait.png``
    (dtheta1, dtheta2) of every recorded run, with the limit cycle |z| = z_lim dashed.

Theory values come from the file's fixed-parameter attributes (kappa, tau_max, I, Gamma), so
the study must fix those (configs/hopf_xi.yaml does) and sweep one axis.
"""

from __future__ import annotations

import h5py
import numpy as np

from figure_common import (figure_parser, missing, parse_arguments, run, save, symbol,
                           write_figure)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (axes_of, fixed_parameter, open_file, recorded_jobs,
                                          require_observables)

REGIMES = {0: ("rest", "tab:blue"), 1: ("limit cycle", "tab:red"), 2: ("transient", "tab:gray")}
SENSES = {1: ", counter-clockwise", -1: ", clockwise", 0: ""}


def limit_cycle_radius(f: h5py.File) -> float:
    """z_lim = tau_max / Gamma * sqrt(I / kappa) (Eq. (3))."""
    kappa, inertia = fixed_parameter(f, "kappa"), fixed_parameter(f, "I")
    return fixed_parameter(f, "tau_max") / fixed_parameter(f, "Gamma") * np.sqrt(inertia / kappa)


def the_axis(f: h5py.File) -> tuple[str, np.ndarray]:
    axes = axes_of(f)
    if len(axes) != 1:
        raise missing(f.filename, f"expected a sweep over one axis (xi), got {axes or 'none'}")
    return axes[0], f[axes[0]][...]


def bifurcation_figure(f: h5py.File, path: str) -> None:
    name, xi = the_axis(f)
    z_lim = limit_cycle_radius(f)
    amplitude, regime = f["amplitude"][...], f["regime"][...]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 2]})

    below = np.abs(xi) < 1
    top.plot(xi[below], np.zeros(below.sum()), "k-", lw=1, label="theory: rest, $|\\xi|<1$")
    top.plot(xi[~below], np.full((~below).sum(), z_lim), "k--", lw=1,
             label=f"theory: $z_{{lim}} = \\tau_{{max}}/\\Gamma\\,\\sqrt{{I/\\kappa}}$"
                   f" = {z_lim:.3g} rad")
    for code, (label, colour) in REGIMES.items():
        chosen = regime == code
        if chosen.any():
            top.plot(xi[chosen], amplitude[chosen], "o", ms=2.5, color=colour, label=label)
    if "threshold" in f:
        found = f["threshold/found"][...].astype(bool).ravel()
        for value in f["threshold/value"][...].ravel()[found]:
            for ax in (top, bottom):
                ax.axvline(value, color="tab:green", lw=1)
            top.annotate(f"{name}* = {value:.10g}", (value, 0.5 * z_lim), xytext=(6, 0),
                         textcoords="offset points", color="tab:green")
    top.set_ylabel("late-time amplitude |z| (rad)")
    top.set_title(f"{f.attrs['study']}: Hopf bifurcation of the odd block")
    top.legend(fontsize="small", loc="upper left")

    bottom.axhline(0, color="k", lw=0.5)
    bottom.plot(xi, f["linear_growth_rate"][...], "k-", lw=1, label="Re $s_+$ (linear theory)")
    bottom.plot(xi[::4], f["fitted_growth_rate"][...][::4], "o", ms=2.5, color="tab:purple",
                label="fitted to the simulation")
    bottom.set_xlabel(f"drive ratio {symbol(name)} = $\\kappa^a/\\Gamma\\,\\sqrt{{I/\\kappa}}$")
    bottom.set_ylabel("growth rate of z = 0 (1/s)")
    bottom.legend(fontsize="small")
    save(fig, path)


def phase_portrait_figure(f: h5py.File, path: str) -> None:
    name, xi = the_axis(f)
    z_lim = limit_cycle_radius(f)
    jobs = recorded_jobs(f)
    if not jobs:
        raise missing(f.filename, "no recorded series (add `record: jobs: [...]` to the study)")
    fig, panels = plt.subplots(1, len(jobs), figsize=(4.2 * len(jobs), 4.4), squeeze=False)
    circle = np.linspace(0, 2 * np.pi, 400)
    for ax, job in zip(panels[0], jobs):
        if "z" not in f[f"series/job_{job}"]:
            raise missing(f.filename, f"job {job} has no recorded series 'z' (list it under "
                                      f"`record: series:`)")
        z = f[f"series/job_{job}/z"][...]
        code = int(f["regime"][job])
        label, colour = REGIMES.get(code, ("?", "k"))
        sense = SENSES.get(int(f["rotation_sense"][job]), "")
        ax.plot(z[:, 0], z[:, 1], color=colour, lw=0.6)
        ax.plot(z[0, 0], z[0, 1], "ko", ms=3, label="start")
        # A run that decays from a small kick is drawn at its own scale, without the cycle.
        reach = np.hypot(z[:, 0], z[:, 1]).max()
        if reach > 0.5 * z_lim:
            ax.plot(z_lim * np.cos(circle), z_lim * np.sin(circle), "k--", lw=0.8,
                    label="$|z| = z_{lim}$")
            reach = max(reach, z_lim)
        ax.set_xlim(-1.15 * reach, 1.15 * reach)
        ax.set_ylim(-1.15 * reach, 1.15 * reach)
        ax.set_aspect("equal")
        ax.set_xlabel(r"$\delta\theta_1$ (rad)")
        ax.set_ylabel(r"$\delta\theta_2$ (rad)")
        ax.set_title(f"{symbol(name)} = {xi[job]:g}: {label}{sense}")
        ax.legend(fontsize="small", loc="upper right")
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/hopf_xi.yaml")])
    args = parse_arguments(parser, argv)
    require_observables(args.results, ("amplitude", "regime", "rotation_sense",
                                       "linear_growth_rate", "fitted_growth_rate"), "hopf_xi.py")
    with open_file(args.results) as f:
        study = str(f.attrs["study"])
        for suffix, draw in (("bifurcation", bifurcation_figure),
                             ("phase_portrait", phase_portrait_figure)):
            write_figure(draw, args.output, study, suffix, f)


if __name__ == "__main__":
    run(main)
