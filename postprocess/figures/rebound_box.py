"""Rebound momenta of the shear-box model against kappa_a/kappa (configs/rebound_box.yaml;
docs/physics/shear-box.md; the lines of the paper's Fig. 3f).

Usage::

    /usr/bin/python3 postprocess/figures/rebound_box.py results/rebound_box.h5 -o results/

writes ``<study>_ratios.png``: p_y,out/p_y,in and p_x,out/p_y,in (signed in the model's frame:
y along the floor's outward normal, x along the floor) against kappa_a/kappa, with the passive
rebound Sigma and zero as thin guides. When the study calibrated Sigma (a ``/calibration``
group), the fitted value and whether the sweep ran at it are in the title. The caption under
the axes (``HANDEDNESS_CAPTION`` of figure_common) states the box's handedness and why its
p_x is cubic.

The file must sweep one axis: ``kappa_a_over_kappa`` (a pseudo-axis, as in the config), or
``kappa_a`` itself with ``kappa`` fixed.
"""

from __future__ import annotations

import h5py
import numpy as np

from figure_common import (HANDEDNESS_CAPTION, caption, figure_parser, kappa_ratio,
                           parse_arguments, run, save, write_figure)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import open_file, require_observables

OBSERVABLES = ("px_out_over_py_in", "py_out_over_py_in")


def ratio_curves(f: h5py.File) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """kappa_a/kappa and the two momentum ratios of every job, in sweep order."""
    return kappa_ratio(f), f["px_out_over_py_in"][...], f["py_out_over_py_in"][...]


def sigma_of(f: h5py.File) -> float | None:
    """The Sigma the sweep ran at: fixed (or fitted and applied) in the root attributes."""
    return float(f.attrs["Sigma"]) if "Sigma" in f.attrs else None


def ratios_figure(f: h5py.File, path: str) -> None:
    x, px, py = ratio_curves(f)
    sigma = sigma_of(f)
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    ax.axhline(0, color="k", lw=0.5)
    if sigma is not None:
        ax.axhline(sigma, color="k", lw=0.5, ls=":", label=f"$\\Sigma$ = {sigma:.4g}")
    ax.plot(x, py, "-", color="tab:blue", lw=1.5, label=r"$p_{y,out}/p_{y,in}$ (box model)")
    ax.plot(x, px, "-", color="tab:red", lw=1.5, label=r"$p_{x,out}/p_{y,in}$ (box model)")
    ax.set_xlabel(r"$\kappa^a/\kappa$")
    ax.set_ylabel("outgoing momentum / incoming normal momentum")
    title = f"{f.attrs['study']}: shear-box rebound"
    if "N" in f.attrs:
        title += f", ring of N = {float(f.attrs['N']):g}"
    if "calibration" in f:
        applied = "applied" if int(f["calibration"].attrs["applied"]) else "not applied"
        title += f"\nSigma calibrated ({applied})"
    ax.set_title(title)
    ax.legend(fontsize="small")
    caption(fig, HANDEDNESS_CAPTION)
    save(fig, path, tight_layout=False)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/rebound_box.yaml")],
                           "directory for the PNG")
    args = parse_arguments(parser, argv)
    require_observables(args.results, OBSERVABLES, "rebound_box.py")
    with open_file(args.results) as f:
        write_figure(ratios_figure, args.output, f.attrs["study"], "ratios", f)


if __name__ == "__main__":
    run(main)
