"""The circular chain's dispersion omega^2(n): the lattice ring's linearised modes against the
closed forms (configs/circular_chain.yaml; paper Supplementary S1 "Geometry 2: circle";
docs/physics/ring-and-flux.md#circular-chain).

Usage::

    /usr/bin/python3 postprocess/figures/circular_chain.py results/circular_chain.h5 -o results/

writes ``<study>_dispersion.png``: per ring size N, Re omega^2 (kappa_a = 0) and Im omega^2
(the largest kappa_a > 0) against the mode n, each in units of the straight chain's at the same
wavenumber q = n / R, R = N a / (2 pi) (a^2 kappa q^4 / m and 2 a^3 kappa_a q^5 / m): the
lattice's as markers, the ring of N inextensible bonds as a line, the continuum circle dashed
and, for Im omega^2, the Supplementary's printed odd term dotted; then prints, per N, the
largest relative gap between the lattice and the ring of N's closed form.
"""

from __future__ import annotations

import sys

import numpy as np

from figure_common import figure_parser, parse_arguments, run, save, write_figure
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import axes_of, open_file

AXES = ["N", "kappa_a", "n"]


def read(path: str) -> dict:
    with open_file(path) as f:
        if axes_of(f) != AXES:
            sys.exit(f"{path}: expected the axes {' '.join(AXES)}, got {axes_of(f)}")
        data = {name: f[name][...] for name in (
            "N", "kappa_a", "n", "omega2_re", "omega2_im", "ring_omega2_re", "ring_omega2_im",
            "circle_omega2_re", "circle_omega2_im", "printed_omega2_im")}
        data["study"] = str(f.attrs["study"])
        for name in ("a", "vertex_mass", "kappa"):
            data[name] = float(f.attrs[name])
    kappa_a = data["kappa_a"]
    if not (kappa_a == 0).any() or not (kappa_a > 0).any():
        sys.exit(f"{path}: needs kappa_a = 0 and some kappa_a > 0")
    return data


def largest_gaps(data: dict) -> list[tuple[int, float]]:
    """Per N, max |omega^2_lattice - omega^2_ring| / |omega^2_ring| over kappa_a and n."""
    lattice = data["omega2_re"] + 1j * data["omega2_im"]
    ring = data["ring_omega2_re"] + 1j * data["ring_omega2_im"]
    gap = np.abs(lattice - ring) / np.abs(ring)
    return [(int(N), float(gap[i].max())) for i, N in enumerate(data["N"])]


def chain_scales(data: dict, N: float, kappa_a: float) -> tuple[np.ndarray, np.ndarray]:
    """The straight chain's Re and Im omega^2 at q = n / R, R = N a / (2 pi)."""
    a, m = data["a"], data["vertex_mass"]
    q = data["n"] * 2 * np.pi / (N * a)
    return a**2 * data["kappa"] * q**4 / m, 2 * a**3 * kappa_a * q**5 / m


def draw(data: dict, path: str) -> None:
    n = data["n"]
    passive = int(np.flatnonzero(data["kappa_a"] == 0)[0])
    active = int(np.argmax(data["kappa_a"]))
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for i, N in enumerate(data["N"]):
        colour = f"C{i}"
        scales = chain_scales(data, N, data["kappa_a"][active])
        for ax, part, k, scale in ((axes[0], "re", passive, scales[0]),
                                   (axes[1], "im", active, scales[1])):
            ax.plot(n, data[f"ring_omega2_{part}"][i, k] / scale, "-", color=colour,
                    label=f"ring of N = {int(N)} (closed form)")
            ax.plot(n, data[f"omega2_{part}"][i, k] / scale, "o", color=colour, mfc="none",
                    label=f"lattice, N = {int(N)}")
            if i == 0:  # in these units the continuum circle is the same for every N
                ax.plot(n, data[f"circle_omega2_{part}"][i, k] / scale, "k--",
                        label="continuum circle")
        if i == 0:
            axes[1].plot(n, data["printed_omega2_im"][i, active] / scales[1], "k:",
                         label="Supplementary, as printed")
    axes[0].set_title(r"Re $\omega^2$ / chain's, $\kappa^a = 0$")
    axes[1].set_title(rf"Im $\omega^2$ / chain's, $\kappa^a = {1e3 * data['kappa_a'][active]:.1f}$"
                      " mN m/rad")
    for ax in axes:
        ax.set_xlabel("mode n")
        ax.set_xticks(n)
        ax.axhline(1.0, color="0.7", lw=0.8)
    axes[0].set_ylabel(r"$\omega^2 / (a^2 \kappa q^4 / m)$")
    axes[1].set_ylabel(r"Im $\omega^2 / (2 a^3 \kappa^a q^5 / m)$")
    axes[1].legend(fontsize=7)
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/circular_chain.yaml")])
    args = parse_arguments(parser, argv)
    data = read(args.results)
    write_figure(draw, args.output, data["study"], "dispersion", data)
    for N, gap in largest_gaps(data):
        print(f"N = {N}: lattice against the ring of N's closed form, largest gap {gap:.1e}")


if __name__ == "__main__":
    run(main)
