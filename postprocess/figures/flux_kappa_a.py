"""Figures of the odd projectile's impact (configs/flux_kappa_a.yaml and its continuum companion
configs/flux_theory.yaml; docs/physics/ring-and-flux.md, continuum.md; paper Fig. 3c-e).

Usage::

    /usr/bin/python3 postprocess/figures/flux_kappa_a.py results/flux_kappa_a.h5 \\
        results/flux_theory.h5 -o results/

writes, named after the lattice study,

``<study>_heat_map.png``
    dtheta_j(t) of every hinge of each recorded run (Fig. 3c), one panel per run, hinge j at
    polar angle 2 pi j / 12 about the centre (j = 9 lands first); the first touch and the
    release are marked.
``<study>_spiral.png``
    the second harmonic (S1, S2) of each recorded run (Fig. 3d), coloured by time, before the
    release grey; the release point is marked.
``<study>_flux.png``
    Psi = Omega exp(<dA/dt / A> t_c), Omega = <S1 S2' - S2 S1'>/<A^2>, against kappa_a/kappa
    for both launch speeds (Fig. 3e), with the continuum theory line (chain_dispersion's flux,
    Eq. (M17)) and two pairs of dashed threshold lines: the continuum's (Im omega = 0 at
    q~ = sgn(kappa~_a) 4 pi, Eq. (M14)) and the lattice's own (the free ring's q = 2 mode,
    growth-rate criterion).
    Jobs that did not rebound (outcome != 0) are drawn as crosses at Psi = 0.

and prints both thresholds side by side.
"""

from __future__ import annotations

import h5py
import numpy as np

from figure_common import figure_parser, missing, parse_arguments, run, save, write_figure
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend
from matplotlib.ticker import MaxNLocator

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (axes_of, fixed_parameter, job_parameters, open_file,
                                          recorded_jobs, require_observables)

SPEED_MARKERS = ("o", "s", "^", "D")
PANELS_PER_ROW = 3


def panel_grid(count: int, width: float, height: float, **options):
    """A figure with `count` panels, PANELS_PER_ROW to a row, as a flat list (extras hidden)."""
    columns = min(count, PANELS_PER_ROW)
    rows = -(-count // columns)
    fig, grid = plt.subplots(rows, columns, figsize=(width * columns, height * rows),
                             squeeze=False, layout="constrained", **options)
    panels = grid.ravel().tolist()
    for extra in panels[count:]:
        extra.set_visible(False)
    return fig, panels[:count]


def thresholds(f: h5py.File) -> np.ndarray:
    """The located thresholds of a results file (one per point of its other axes)."""
    if "threshold" not in f:
        raise missing(f.filename, "no threshold group (the study needs a `threshold:` block)")
    found = f["threshold/found"][...].astype(bool).ravel()
    if not found.any():
        raise missing(f.filename, f"the threshold search found no crossing: "
                                  f"{f['threshold/message'][...].ravel()[0]!r}")
    return f["threshold/value"][...].ravel()[found]


def recorded_runs(f: h5py.File, series: str) -> list[tuple[int, dict[str, float]]]:
    """The recorded jobs with their parameters, in index order; each must hold `series`."""
    jobs = recorded_jobs(f)
    if not jobs:
        raise missing(f.filename, "no recorded series (add `record: jobs: [...]` to the study)")
    for job in jobs:
        if series not in f[f"series/job_{job}"]:
            raise missing(f.filename, f"job {job} has no recorded series {series!r} (list it "
                                      f"under `record: series:`)")
    return [(job, job_parameters(f, job)) for job in jobs]


def observable(f: h5py.File, name: str, job: int) -> float:
    """A per-job observable of one job of the grid."""
    return float(f[name][...].reshape(-1)[job])


def run_title(values: dict[str, float], kappa: float) -> str:
    return (f"$\\kappa^a/\\kappa$ = {values['kappa_a'] / kappa:+.3f}, "
            f"$v_0$ = {values['v0']:g} m/s")


def heat_map_figure(f: h5py.File, path: str) -> None:
    kappa = fixed_parameter(f, "kappa")
    jobs = recorded_runs(f, "dtheta")
    fig, panels = panel_grid(len(jobs), 3.4, 3.6, sharey=True)
    extreme = max(np.abs(f[f"series/job_{job}/dtheta"][...]).max() for job, _ in jobs)
    image = None
    for ax, (job, values) in zip(panels, jobs):
        series = f[f"series/job_{job}"]
        time, dtheta = series["time"][...], series["dtheta"][...]
        image = ax.pcolormesh(np.arange(dtheta.shape[1]), time, dtheta, cmap="RdBu_r",
                              vmin=-extreme, vmax=extreme, shading="nearest")
        for name, style in (("first_contact_time", ":"), ("release_time", "--")):
            t = observable(f, name, job)
            if np.isfinite(t):
                ax.axhline(t, color="k", ls=style, lw=0.8)
        ax.set_xlabel("hinge j")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel("t (s)")
        ax.set_title(run_title(values, kappa), fontsize="small")
    fig.colorbar(image, ax=panels, label=r"$\delta\theta_j$ (rad)")
    fig.suptitle(f"{f.attrs['study']}: hinge deviations (hinges counter-clockwise, j = 9 "
                 f"lands first; dotted: first touch, dashed: release)", fontsize="medium")
    save(fig, path, tight_layout=False)


def spiral_figure(f: h5py.File, path: str) -> None:
    kappa = fixed_parameter(f, "kappa")
    jobs = recorded_runs(f, "modes")
    fig, panels = panel_grid(len(jobs), 3.6, 3.6)
    for ax, (job, values) in zip(panels, jobs):
        series = f[f"series/job_{job}"]
        time, modes = series["time"][...], series["modes"][...]
        release = observable(f, "release_time", job)
        after = time >= release if np.isfinite(release) else np.zeros(time.shape, bool)
        ax.plot(modes[~after, 0], modes[~after, 1], color="0.6", lw=0.8, label="in contact")
        points = ax.scatter(modes[after, 0], modes[after, 1], c=time[after], s=2,
                            cmap="viridis", label="after release")
        if after.any():
            ax.plot(*modes[np.argmax(after)], "r*", ms=8, label="release")
            fig.colorbar(points, ax=ax, label="t (s)")
        reach = 1.1 * np.abs(modes).max()
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ax.axhline(0, color="k", lw=0.3)
        ax.axvline(0, color="k", lw=0.3)
        ax.set_xlabel("$S_1$ (rad)")
        ax.set_ylabel("$S_2$ (rad)")
        psi = observable(f, "flux", job)
        ax.set_title(f"{run_title(values, kappa)}\n$\\Psi$ = {psi:+.3g} rad/s",
                     fontsize="small")
    panels[0].legend(fontsize="x-small", loc="upper left")
    save(fig, path, tight_layout=False)


def flux_figure(lattice: h5py.File, theory: h5py.File, path: str) -> tuple[float, float]:
    kappa = fixed_parameter(lattice, "kappa")
    if axes_of(lattice) != ["v0", "kappa_a"]:
        raise missing(lattice.filename, f"expected the axes (v0, kappa_a) of "
                                        f"configs/flux_kappa_a.yaml, got {axes_of(lattice)}")
    lattice_threshold = float(np.unique(thresholds(lattice))[0])
    continuum_threshold = float(thresholds(theory)[0])
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    kappa_a = lattice["kappa_a"][...]
    flux, outcome = lattice["flux"][...], lattice["outcome"][...]
    for row, v0 in enumerate(lattice["v0"][...]):
        marker = SPEED_MARKERS[row % len(SPEED_MARKERS)]
        rebound = outcome[row] == 0
        for sign, colour in ((1, "tab:red"), (-1, "tab:blue")):
            chosen = rebound & (np.sign(kappa_a) == sign)
            ax.plot(kappa_a[chosen] / kappa, flux[row, chosen], marker, ms=4, color=colour,
                    mfc="none" if row else colour,
                    label=f"lattice, $v_0$ = {v0:g} m/s" if sign == 1 else None)
        zero = rebound & (kappa_a == 0)
        ax.plot(kappa_a[zero] / kappa, flux[row, zero], marker, ms=4, color="k",
                mfc="none" if row else "k")
        if (~rebound).any():
            ax.plot(kappa_a[~rebound] / kappa, np.zeros((~rebound).sum()), "x", color="k",
                    label=f"no rebound ($v_0$ = {v0:g} m/s)")
    # The theory line jumps at kappa_a = 0 (the phase rate carries sgn(kappa_a)): one branch
    # per sign.
    theory_kappa_a, theory_flux = theory["kappa_a"][...], theory["flux"][...]
    for sign in (1, -1):
        side = np.sign(theory_kappa_a) == sign
        ax.plot(theory_kappa_a[side] / kappa, theory_flux[side], "k-", lw=1,
                label="continuum theory (Eq. (M17))" if sign == 1 else None)
    for value, style, label in ((continuum_threshold, "--", "continuum threshold (Eq. (M14))"),
                                (lattice_threshold, ":", "lattice threshold (free ring, q = 2)")):
        for sign in (1, -1):
            ax.axvline(sign * value / kappa, color="0.4", ls=style, lw=1,
                       label=label if sign == 1 else None)
    ax.axhline(0, color="k", lw=0.3)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel(r"$\kappa^a / \kappa$")
    ax.set_ylabel(r"$\Psi$ (rad/s), $t_c$ = %g s" % fixed_parameter(lattice, "t_c"))
    ax.set_title(f"{lattice.attrs['study']}: flux of the odd projectile "
                 f"(red $\\kappa^a > 0$, blue $\\kappa^a < 0$)", fontsize="medium")
    ax.legend(fontsize="x-small", loc="upper right")
    save(fig, path)
    return lattice_threshold, continuum_threshold


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("lattice", "results file of configs/flux_kappa_a.yaml"),
                                     ("theory", "results file of configs/flux_theory.yaml")])
    args = parse_arguments(parser, argv)
    require_observables(args.lattice, ("flux", "outcome", "first_contact_time", "release_time"),
                        "flux_kappa_a.py")
    require_observables(args.theory, ("flux",), "flux_kappa_a.py (the theory line)")
    with open_file(args.lattice) as lattice, open_file(args.theory) as theory:
        study = str(lattice.attrs["study"])
        for suffix, draw in (("heat_map", heat_map_figure), ("spiral", spiral_figure)):
            write_figure(draw, args.output, study, suffix, lattice)
        lattice_value, continuum_value = write_figure(flux_figure, args.output, study, "flux",
                                                      lattice, theory)
        kappa = fixed_parameter(lattice, "kappa")
        print(f"threshold kappa_a,c (N m/rad)   lattice (free ring, q = 2): {lattice_value:.6e}"
              f" (kappa_a/kappa = {lattice_value / kappa:.4f})   continuum (Eq. (M14)): "
              f"{continuum_value:.6e} ({continuum_value / kappa:.4f})   "
              f"lattice/continuum = {lattice_value / continuum_value:.4f}")


if __name__ == "__main__":
    run(main)
