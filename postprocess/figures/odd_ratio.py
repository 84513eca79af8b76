"""Figures of the odd-ratio calibration (configs/odd_ratio.yaml; paper S2, Fig. S3).

Usage::

    /usr/bin/python3 postprocess/figures/odd_ratio.py results/odd_ratio.h5 -o results/ \\
        [--geometry results/wall_geometry.h5]

writes, named after the study,

``<study>_ratios.png`` (Fig. S3 C)
    top: the odd ratio nu^o = -du_xy/du_yy against kappa_a/kappa, with the cubic fit
    nu^o = c1 r + c3 r^3 of these points (the calibration the impact study uses) and the
    paper's 0.58 r - 0.03 r^3 dashed; bottom: the Poisson ratio nu = -du_xx/du_yy.
``<study>_moduli.png`` (Fig. S3 D)
    top: the odd modulus K^o = d sigma_xy/d u_yy (clamped rows); bottom: Young's modulus E.
``<study>_wall.png`` (Fig. S3 A, with ``--geometry``)
    the undeformed wall from the tables of configs/wall_geometry.yaml: bars, powered
    hexagons shaded, anchored vertices marked.

Slopes are the polynomial fits at u_yy = 0 (points) and the exact tangents (line). The cubic
fit's coefficients and rms residual are printed and written on the figure;
figure_common.calibration_fit() makes the same fit for steering_nu_o.py, so both figures use
the same map kappa_a/kappa -> nu^o.
"""

from __future__ import annotations

import h5py
import numpy as np

from figure_common import (PAPER_C1, PAPER_C3, figure_parser, kappa_ratio, odd_cubic,
                           parse_arguments, run, save, write_figure)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import open_file, require_observables, wall_tables

OBSERVABLES = ("nu_o", "nu", "K_o", "E", "nu_o_linear", "nu_linear", "K_o_linear", "E_linear")


def slopes_figure(f: h5py.File, path: str, title: str, panels, decorate=None) -> None:
    """Two panels against kappa_a/kappa of (observable, colour, rows, y label): the fit slopes
    (points) and the exact tangents (line, the observable's *_linear twin)."""
    r = kappa_ratio(f)
    fig, axes = plt.subplots(2, 1, figsize=(5.6, 6.4), sharex=True)
    for ax, (name, colour, rows, ylabel) in zip(axes, panels):
        ax.plot(r, f[name][...], "o", ms=4, color=colour,
                label=f"fit slope at $u_{{yy}}=0$ ({rows} rows)")
        ax.plot(r, f[name + "_linear"][...], "-", lw=0.8, color=colour, label="exact tangent")
        ax.set_ylabel(ylabel)
    if decorate:
        decorate(axes[0], r)
    axes[0].set_title(f"{f.attrs['study']}: {title}")
    for ax in axes:
        ax.legend(fontsize="small")
    axes[1].set_xlabel(r"$\kappa^a/\kappa$")
    save(fig, path)


def ratios_figure(f: h5py.File, path: str) -> None:
    c1, c3, rms = odd_cubic(kappa_ratio(f), f["nu_o"][...])

    def fits(ax, r):
        line = np.linspace(r.min(), r.max(), 200)
        ax.plot(line, c1 * line + c3 * line**3, "k-", lw=1,
                label=f"cubic: {c1:.3f} r {c3:+.3f} r$^3$ (rms {rms:.1e})")
        ax.plot(line, PAPER_C1 * line + PAPER_C3 * line**3, "k--", lw=1,
                label="paper: 0.58 r - 0.03 r$^3$")

    slopes_figure(f, path, "calibration of the odd ratio (S2)",
                  [("nu_o", "tab:red", "sliding", r"odd ratio $\nu^o = -du_{xy}/du_{yy}$"),
                   ("nu", "tab:blue", "sliding", r"Poisson ratio $\nu = -du_{xx}/du_{yy}$")],
                  fits)
    print(f"nu^o = {c1:.4f} r {c3:+.4f} r^3, rms residual {rms:.2e} "
          f"(paper: {PAPER_C1} r {PAPER_C3:+} r^3)")


def moduli_figure(f: h5py.File, path: str) -> None:
    slopes_figure(f, path, "moduli of the odd wall (S2)",
                  [("K_o", "tab:purple", "clamped",
                    r"odd modulus $K^o = d\sigma_{xy}/du_{yy}$ (N/m)"),
                   ("E", "tab:green", "sliding",
                    r"Young's modulus $E = d\sigma_{yy}/du_{yy}$ (N/m)")])


def draw_wall(ax, tables: dict[str, dict[str, np.ndarray]], a: float = 0.075) -> None:
    """Bars, powered hexagons (shaded) and anchored vertices of the wall at rest."""
    from matplotlib.patches import RegularPolygon

    v, bonds, hexagons = tables["vertices"], tables["bonds"], tables["hexagons"]
    for x, y, ring in zip(hexagons["x"], hexagons["y"], hexagons["ring"]):
        if ring >= 0:
            ax.add_patch(RegularPolygon((x, y), 6, radius=a, facecolor="tab:red", alpha=0.25,
                                        edgecolor="none"))
    for i, j in zip(bonds["i"].astype(int), bonds["j"].astype(int)):
        ax.plot(v["x"][[i, j]], v["y"][[i, j]], "k-", lw=1)
    anchored = v["fixed_x"].astype(bool) & v["fixed_y"].astype(bool)
    ax.plot(v["x"][~anchored], v["y"][~anchored], "o", ms=3, color="0.3")
    ax.plot(v["x"][anchored], v["y"][anchored], "s", ms=4, color="tab:blue", label="anchored")
    ax.set_aspect("equal")


def wall_figure(geometry: str, path: str) -> None:
    tables = wall_tables(geometry)
    fig, ax = plt.subplots(figsize=(8, 4.2))
    draw_wall(ax, tables)
    n_motor = len(tables["motors"]["j"])
    n_rings = int(np.nanmax(tables["hexagons"]["ring"])) + 1
    ax.set_title(f"odd wall: {n_rings} powered hexagons (shaded), {n_motor} powered vertices")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize="small", loc="upper right")
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/odd_ratio.yaml")])
    parser.add_argument("--geometry", help="results file of configs/wall_geometry.yaml")
    args = parse_arguments(parser, argv)
    require_observables(args.results, OBSERVABLES, "odd_ratio.py")
    with open_file(args.results) as f:
        study = str(f.attrs["study"])
        for suffix, draw in (("ratios", ratios_figure), ("moduli", moduli_figure)):
            write_figure(draw, args.output, study, suffix, f)
    if args.geometry:
        write_figure(wall_figure, args.output, study, "wall", args.geometry)


if __name__ == "__main__":
    run(main)
