"""Fig. 3e's inset: the odd chain's wave equation (Eq. (4)) integrated in time, against the
dispersion relation (configs/chain_wave.yaml; docs/physics/continuum.md#time-evolution).

Usage::

    /usr/bin/python3 postprocess/figures/chain_wave.py results/chain_wave.h5 -o results/

writes ``<study>_inset.png``: the hinge-angle field dtheta(lambda, t) = a h_xx of the recorded
job at the largest recorded kappa_a from the paper's second harmonic (the inset's colour map),
and against kappa_a the growth rate and the phase rate of (S1, S2): integrated from the
dominant travelling branch (on the dispersion relation's line), and from the second harmonic
by the ratio of averages (through 0 smoothly) and unweighted (jumping at 0, as the line
does); then prints the largest gap between the travelling runs and the dispersion relation.
"""

from __future__ import annotations

import sys

import numpy as np

from figure_common import figure_parser, parse_arguments, run, save, write_figure
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import axes_of, open_file

AXES = ["travelling", "kappa_a"]
NAMES = ("growth_rate", "phase_rate", "unweighted_phase_rate", "dominant_growth_rate",
         "dominant_phase_rate")


def read(path: str) -> dict:
    with open_file(path) as f:
        if axes_of(f) != AXES or list(f["travelling"][...]) != [0, 1]:
            sys.exit(f"{path}: expected the axes travelling = [0, 1], kappa_a; got {axes_of(f)}")
        data = {name: f[name][...] for name in NAMES}
        data["kappa_a"] = f["kappa_a"][...]
        data["study"] = str(f.attrs["study"])
        recorded = [int(name.split("_")[1]) for name in f["series"]] if "series" in f else []
        count = len(data["kappa_a"])
        inset = [job for job in recorded if job < count]  # from the second harmonic
        if not inset:
            sys.exit(f"{path}: no recorded job from the second harmonic (travelling = 0)")
        job = max(inset, key=lambda j: data["kappa_a"][j])
        group = f[f"series/job_{job}"]
        data["inset"] = {"kappa_a": data["kappa_a"][job], "time": group["time"][...],
                         "dtheta": group["dtheta"][...]}
    return data


def dispersion_gaps(data: dict) -> tuple[float, float]:
    """Largest |travelling run - dominant mode| of the growth rate and the phase rate, away
    from kappa_a = 0 (where the closed-form line takes 0 by convention)."""
    moving = data["kappa_a"] != 0
    growth = np.abs(data["growth_rate"][1] - data["dominant_growth_rate"][1])[moving]
    phase = np.abs(data["phase_rate"][1] - data["dominant_phase_rate"][1])[moving]
    return float(growth.max()), float(phase.max())


def draw(data: dict, path: str) -> None:
    k = 1e3 * data["kappa_a"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    inset = data["inset"]
    field = inset["dtheta"]
    limit = np.abs(field).max()
    lam = np.arange(field.shape[1] + 1) / field.shape[1]
    t = inset["time"]
    mesh = axes[0].pcolormesh(t, lam, np.vstack([field.T, field.T[:1]]), cmap="RdBu_r",
                              vmin=-limit, vmax=limit, shading="nearest")
    fig.colorbar(mesh, ax=axes[0], label=r"$\delta\theta = a\,h_{xx}$ (rad)")
    axes[0].set_xlabel("t (s)")
    axes[0].set_ylabel(r"$\lambda = x / L$")
    axes[0].set_title(rf"Eq. (4) in time, $\kappa^a = {1e3 * inset['kappa_a']:.1f}$ mN m/rad")
    axes[1].plot(k, data["dominant_growth_rate"][0], "k-", label="dispersion relation")
    axes[1].plot(k, data["growth_rate"][1], "o", mfc="none", label="travelling branch")
    axes[1].plot(k, data["growth_rate"][0], "s", ms=3, label="second harmonic")
    axes[1].axhline(0, color="0.7", lw=0.8)
    axes[1].set_ylabel(r"growth rate $\langle \dot A / A \rangle$ (1/s)")
    positive = data["kappa_a"] > 0
    negative = data["kappa_a"] < 0
    for side in (negative, positive):
        axes[2].plot(k[side], data["dominant_phase_rate"][0][side], "k-",
                     label="dispersion relation" if side is positive else None)
    axes[2].plot(k, data["phase_rate"][1], "o", mfc="none", label="travelling branch")
    axes[2].plot(k, data["phase_rate"][0], "s", ms=3, label="second harmonic, ratio of averages")
    axes[2].plot(k, data["unweighted_phase_rate"][0], "x", ms=4,
                 label="second harmonic, unweighted")
    axes[2].set_ylabel(r"phase rate of $(S_1, S_2)$ (rad/s)")
    for ax in axes[1:]:
        ax.set_xlabel(r"$\kappa^a$ (mN m/rad)")
        ax.legend(fontsize=7)
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/chain_wave.yaml")])
    args = parse_arguments(parser, argv)
    data = read(args.results)
    write_figure(draw, args.output, data["study"], "inset", data)
    growth, phase = dispersion_gaps(data)
    print(f"travelling branch against the dispersion relation: growth rate {growth:.1e} 1/s, "
          f"phase rate {phase:.1e} rad/s")


if __name__ == "__main__":
    run(main)
