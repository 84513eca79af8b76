"""Rebound momenta of the shear-box model against kappa_a/kappa (configs/rebound_box.yaml;
docs/physics/shear-box.md; the lines of the paper's Fig. 3f).

Usage::

    /usr/bin/python3 postprocess/figures/rebound_box.py results/rebound_box.h5 -o results/

writes ``<study>_ratios.png``: p_y,out/p_y,in and p_x,out/p_y,in (signed in the model's frame:
y along the floor's outward normal, x along the floor) against kappa_a/kappa, with the passive
rebound Sigma and zero as thin guides. When the study calibrated Sigma (a ``/calibration``
group), the fitted value and whether the sweep ran at it are in the title. The caption under
the axes (``HANDEDNESS_CAPTION``) states the box's handedness and why its p_x is cubic.

The file must sweep one axis: ``kappa_a_over_kappa`` (a pseudo-axis, as in the config), or
``kappa_a`` itself with ``kappa`` fixed.
"""

from __future__ import annotations

import sys

import h5py
import numpy as np

from figure_common import axes_of, figure_parser, parse_arguments, save, write_figure
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend


HANDEDNESS_CAPTION = (
    r"Box: $\theta = -\arctan(8\pi\kappa^a/N\kappa)$, the ring's handedness: $p_x$ has the sign "
    r"of $\kappa^a$. Near $\kappa^a = 0$ the box's $p_x/p_{y,in} = \Sigma\pi^2|\theta|^3/8$ is "
    "cubic:\nits floor is frictionless and the first-order push of its odd stiffness averages "
    "out over the contact;\nthe lattice's $p_x$ is linear, carried by the wall's friction on "
    "the travelling wave.")


def caption(fig, text: str) -> None:
    """Lays `fig` out above a band for `text` and writes it there (then save the figure with
    tight_layout=False, which would undo the band)."""
    band = 0.03 * (text.count("\n") + 1) + 0.01
    fig.tight_layout(rect=(0, band, 1, 1))
    fig.text(0.5, 0.01, text, ha="center", va="bottom", fontsize="x-small")


def ratio_curves(f: h5py.File) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """kappa_a/kappa and the two momentum ratios of every job, in sweep order."""
    axes = axes_of(f)
    if len(axes) != 1:
        sys.exit(f"{f.filename}: expected a sweep over one axis, got {axes or 'none'}")
    axis = axes[0]
    if axis == "kappa_a_over_kappa":
        x = f[axis][...]
    elif axis == "kappa_a" and "kappa" in f.attrs:
        x = f[axis][...] / float(f.attrs["kappa"])
    else:
        sys.exit(f"{f.filename}: sweep kappa_a_over_kappa, or kappa_a with kappa fixed "
                 f"(got the axis {axis!r})")
    return x, f["px_out_over_py_in"][...], f["py_out_over_py_in"][...]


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
    with h5py.File(args.results, "r") as f:
        write_figure(ratios_figure, args.output, f.attrs["study"], "ratios", f)


if __name__ == "__main__":
    main()
