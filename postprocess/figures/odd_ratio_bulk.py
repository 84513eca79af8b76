"""The odd ratio's bulk limit: self-similar walls against the periodic bulk
(configs/odd_ratio_sizes.yaml, configs/odd_ratio_bulk.yaml; paper S2, Fig. S3;
docs/physics/odd-wall.md#bulk-limit).

Usage::

    /usr/bin/python3 postprocess/figures/odd_ratio_bulk.py results/odd_ratio_sizes.h5 \\
        results/odd_ratio_bulk.h5 -o results/

writes ``<sizes study>_convergence.png``: against 1/columns of each wall (the bulk at 0), the
cubic fit nu^o = c1 r + c3 r^3 over the swept r = kappa_a/kappa (c1 and c3, with the paper's
0.58 and -0.03 dashed), the Poisson ratio nu and Young's modulus E of the passive wall, and the
slope of K^o in r (the clamped rows, with the bulk's two limits: no lateral strain and no
lateral stress), and a table of the same numbers. The walls' rows and columns are the sizes
file's derived parameters (stored per job).
"""

from __future__ import annotations

import h5py
import numpy as np

from figure_common import (PAPER_C1, PAPER_C3, figure_parser, kappa_ratio, missing, odd_cubic,
                           parse_arguments, run, save, write_figure)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (axes_of, open_file, parameter_values,
                                          require_observables)


def wall_sizes(f: h5py.File) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of each wall of the sizes file (derived from its ``size`` axis, stored
    per job)."""
    if axes_of(f) != ["size", "kappa_ratio"]:
        raise missing(f.filename, f"expected the axes size kappa_ratio, got {axes_of(f)}")
    return parameter_values(f, "rows")[:, 0], parameter_values(f, "columns")[:, 0]


def slope(r: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y = c r over the swept r (the bulk's K^o is exactly linear in r,
    the walls' has a small cubic part)."""
    return float(np.dot(r, y) / np.dot(r, r))


def convergence(sizes: h5py.File, bulk: h5py.File) -> dict:
    rows, columns = wall_sizes(sizes)
    r = sizes["kappa_ratio"][...]
    passive = int(np.argmin(np.abs(r)))
    if r[passive] != 0:
        raise missing(sizes.filename, "no passive job (kappa_ratio = 0) to read nu and E from")
    fits = [odd_cubic(r, sizes["nu_o_linear"][i]) for i in range(len(rows))]
    rb = kappa_ratio(bulk)
    bulk_fit = odd_cubic(rb, bulk["nu_o"][...])
    b0 = int(np.argmin(np.abs(rb)))
    mu, B, K = (float(bulk[n][b0]) for n in ("shear_modulus", "bulk_modulus", "K_o"))
    return {
        "rows": rows, "columns": columns,
        "c1": np.array([f[0] for f in fits]), "c3": np.array([f[1] for f in fits]),
        "nu": sizes["nu_linear"][:, passive], "E": sizes["E_linear"][:, passive],
        "K_o": np.array([slope(r, sizes["K_o_linear"][i]) for i in range(len(rows))]),
        "bulk": {"c1": bulk_fit[0], "c3": bulk_fit[1], "nu": float(bulk["nu"][b0]),
                 "E": float(bulk["E"][b0]), "K_o": slope(rb, bulk["K_o"][...]),
                 "K_o_free": slope(rb, bulk["K_o"][...]) * 2 * B / (B + mu)},
    }


def table_lines(c: dict) -> list[str]:
    lines = ["wall        c1 (nu^o)  c3 (nu^o)   nu        E (N/m)  dK^o/dr (N/m)"]
    for i in range(len(c["rows"])):
        lines.append(f"{int(c['rows'][i]):>2} x {int(c['columns'][i]):<4}   {c['c1'][i]:.4f}   "
                     f"{c['c3'][i]:+.4f}   {c['nu'][i]:.5f}   {c['E'][i]:7.2f}   "
                     f"{c['K_o'][i]:6.2f}")
    b = c["bulk"]
    lines.append(f"bulk        {b['c1']:.4f}   {b['c3']:+.4f}   {b['nu']:.5f}   {b['E']:7.2f}   "
                 f"{b['K_o']:6.2f} / {b['K_o_free']:.2f}")
    lines.append(f"paper       {PAPER_C1:.4f}   {PAPER_C3:+.4f}")
    return lines


def convergence_figure(sizes: h5py.File, bulk: h5py.File, path: str) -> None:
    c = convergence(sizes, bulk)
    x = 1.0 / c["columns"]
    fig, axes = plt.subplots(2, 3, figsize=(13.0, 6.8))
    panels = [("c1", r"$c_1$ of $\nu^o = c_1 r + c_3 r^3$", PAPER_C1),
              ("c3", r"$c_3$", PAPER_C3), ("nu", r"$\nu$ (passive)", None),
              ("E", r"$E$ (passive), N/m", None), ("K_o", r"$dK^o/dr$, N/m (clamped rows)", None)]
    for ax, (key, label, paper) in zip(axes.flat, panels):
        ax.plot(x, c[key], "o-", color="tab:blue", label="walls")
        ax.plot([0], [c["bulk"][key]], "s", color="k", ms=7, label="bulk (periodic cell)")
        ax.axhline(c["bulk"][key], color="k", lw=0.5)
        if key == "K_o":
            ax.axhline(c["bulk"]["K_o_free"], color="k", lw=0.5, ls="--",
                       label="bulk, no lateral stress")
        if paper is not None:
            ax.axhline(paper, color="tab:red", ls="--", lw=1, label="paper (Fig. S3C)")
        ax.set_xlabel("1 / columns")
        ax.set_ylabel(label)
        ax.set_xlim(left=-0.005)
        ax.legend(fontsize="x-small")
    text = axes.flat[5]
    text.axis("off")
    # The table fills its panel from the left edge of the figure's third column: at 6.5 pt
    # its widest line (about 70 characters) fits the panel's width.
    text.text(-0.12, 1.0, "\n".join(table_lines(c)), family="monospace", fontsize=6.5,
              va="top", transform=text.transAxes)
    fig.suptitle(f"{sizes.attrs['study']}: self-similar walls (rows x columns) and the bulk")
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("sizes", "results file of configs/odd_ratio_sizes.yaml"),
                                     ("bulk", "results file of configs/odd_ratio_bulk.yaml")],
                           "directory for the PNG")
    args = parse_arguments(parser, argv)
    require_observables(args.sizes, ("nu_o_linear", "nu_linear", "E_linear", "K_o_linear"),
                        "odd_ratio_bulk.py")
    require_observables(args.bulk, ("nu_o", "nu", "E", "K_o", "shear_modulus", "bulk_modulus"),
                        "odd_ratio_bulk.py")
    with open_file(args.sizes) as sizes, open_file(args.bulk) as bulk:
        write_figure(convergence_figure, args.output, sizes.attrs["study"], "convergence",
                     sizes, bulk)


if __name__ == "__main__":
    run(main)
