"""Fig. 3f: rebound momenta of the odd projectile against kappa_a/kappa, the lattice against the
shear-box model (configs/rebound_momenta.yaml, configs/rebound_box.yaml,
configs/rebound_box_lattice.yaml; docs/physics/ring-and-flux.md#rebound, shear-box.md).

Usage::

    /usr/bin/python3 postprocess/figures/rebound_momenta.py results/rebound_momenta.h5 \\
        --box results/rebound_box.h5 [--box-lattice results/rebound_box_lattice.h5] -o results/

writes ``rebound_momenta_ratios.png``: p_y,out/p_y,in (top) and p_x,out/p_y,in (bottom) of the
ring's centre of mass after its last release from the wall, one marker series per launch speed,
with the box model's lines at the paper's Sigma = 0.42 (solid) and at Sigma fitted to the
lattice's passive rebound (dashed). The wall damping the lattice ran at (calibrated) is in the
title. Both files are signed in the same frame: y along the wall's outward normal (a rebound has
p_y,out > 0), x along the wall, and the box carries the ring's handedness (theta =
-arctan(8 pi kappa_a/(N kappa))), so every p_x curve has the sign of kappa_a. The caption says
why the box's p_x is cubic near kappa_a = 0 where the lattice's is linear.
"""

from __future__ import annotations

import h5py
import numpy as np

from figure_common import (HANDEDNESS_CAPTION, caption, figure_parser, kappa_ratio, missing,
                           parse_arguments, run, save, write_figure)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (axes_of, fixed_parameter, open_file,
                                          require_observables)

RATIOS = ("px_out_over_py_in", "py_out_over_py_in")


def lattice_curves(f: h5py.File) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Launch speeds, kappa_a/kappa and the two ratios [speed, kappa_a] of the lattice sweep,
    NaN where a job did not rebound (outcome != 0)."""
    axes = axes_of(f)
    if axes != ["v0", "kappa_a_over_kappa"]:
        raise missing(f.filename, f"expected the axes v0 kappa_a_over_kappa, got {axes}")
    rebounded = f["outcome"][...] == 0
    px = np.where(rebounded, f["px_out_over_py_in"][...], np.nan)
    py = np.where(rebounded, f["py_out_over_py_in"][...], np.nan)
    return f["v0"][...], f["kappa_a_over_kappa"][...], px, py


def rebound_figure(lattice: h5py.File, box: h5py.File, box_lattice: h5py.File | None,
                   path: str) -> None:
    speeds, x, px, py = lattice_curves(lattice)
    fig, (ax_y, ax_x) = plt.subplots(2, 1, figsize=(6.4, 7.0), sharex=True)
    markers = ["o", "s", "^", "D"]
    for i, v0 in enumerate(speeds):
        style = dict(ls="none", marker=markers[i % len(markers)], ms=4, mfc="none")
        ax_y.plot(x, py[i], color="tab:blue", label=f"lattice, $v_0$ = {v0:g} m/s", **style)
        ax_x.plot(x, px[i], color="tab:red", label=f"lattice, $v_0$ = {v0:g} m/s", **style)
    boxes = [(box, "-")] + ([(box_lattice, "--")] if box_lattice is not None else [])
    for f, ls in boxes:
        bx, bpx, bpy = kappa_ratio(f), f["px_out_over_py_in"][...], f["py_out_over_py_in"][...]
        label = f"box, $\\Sigma$ = {fixed_parameter(f, 'Sigma'):.3f}"
        if "calibration" in f:
            label += " (fitted to the lattice)"
        ax_y.plot(bx, bpy, ls, color="k", lw=1.2, label=label)
        ax_x.plot(bx, bpx, ls, color="k", lw=1.2, label=label)
    ax_x.axhline(0, color="k", lw=0.5)
    ax_y.set_ylabel(r"$p_{y,out}/p_{y,in}$")
    ax_x.set_ylabel(r"$p_{x,out}/p_{y,in}$")
    ax_x.set_xlabel(r"$\kappa^a/\kappa$")
    title = f"{lattice.attrs['study']}: ring of {float(lattice.attrs['N']):g} hitting a wall"
    if "contact_damping" in lattice.attrs:
        title += f"\nwall damping {float(lattice.attrs['contact_damping']):.4g} N s/m"
        if "calibration" in lattice:
            title += " (calibrated)"
    ax_y.set_title(title)
    ax_y.legend(fontsize="x-small")
    ax_x.legend(fontsize="x-small")
    caption(fig, HANDEDNESS_CAPTION)
    save(fig, path, tight_layout=False)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/rebound_momenta.yaml")],
                           "directory for the PNG")
    parser.add_argument("--box", required=True, help="results of configs/rebound_box.yaml")
    parser.add_argument("--box-lattice", help="results of configs/rebound_box_lattice.yaml")
    args = parse_arguments(parser, argv)
    require_observables(args.results, RATIOS + ("outcome",), "rebound_momenta.py")
    for box_file in (args.box, args.box_lattice):
        if box_file:
            require_observables(box_file, RATIOS, "rebound_momenta.py (the box lines)")
    with open_file(args.results) as lattice, open_file(args.box) as box:
        if args.box_lattice:
            with open_file(args.box_lattice) as box_lattice:
                write_figure(rebound_figure, args.output, lattice.attrs["study"], "ratios",
                             lattice, box, box_lattice)
        else:
            write_figure(rebound_figure, args.output, lattice.attrs["study"], "ratios",
                         lattice, box, None)


if __name__ == "__main__":
    run(main)
