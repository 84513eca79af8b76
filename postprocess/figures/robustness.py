"""Sobol' indices with their bootstrap intervals of sampling studies' outputs (the paper study
of docs/physics/sensitivity.md#paper-study): one panel per output and grid point, S1 and ST per
input, and the table of docs/physics/sensitivity.md (mean, standard deviation, 5-95% range,
the indices with their intervals) as robustness_table.md beside the PNG.

Usage: robustness.py RESULTS.h5 [RESULTS.h5 ...] [-o DIR] [--outputs threshold,flux,alpha]
"""

from __future__ import annotations

import sys

import figure_common
from figure_common import plt, save

import numpy as np
import xarray as xr

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import open_file, read_sensitivity


def sensitivity_outputs(path: str) -> list[str]:
    """The outputs a results file's /sensitivity group holds, in its order."""
    with open_file(path) as f:
        if "sensitivity" not in f:
            raise SystemExit(f"{path} has no /sensitivity group: run a study with a sample: "
                             "block and design: saltelli")
        return list(f["sensitivity"].keys())


def panels(paths: list[str], wanted: set[str] | None) -> list[tuple[str, str, str, xr.Dataset]]:
    """(study, output, grid point label, the point's statistics) of every panel to draw."""
    out = []
    for path in paths:
        with open_file(path) as f:
            study = f.attrs["study"]
            study = study.decode() if isinstance(study, bytes) else str(study)
        for output in sensitivity_outputs(path):
            if wanted and output not in wanted:
                continue
            s = read_sensitivity(path, output)
            if "S1" not in s:
                continue
            grid = [d for d in s["mean"].dims if d != "point"]
            stacked = s.stack(at=grid) if grid else s.isel(point=[0]).rename(point="at")
            for k in range(stacked.sizes["at"]):
                point = stacked.isel(at=k)
                label = ", ".join(f"{d} = {float(point[d]):.4g}" for d in grid)
                out.append((study, output, label, point.load()))
    return out


def table(rows: list[tuple[str, str, str, xr.Dataset]]) -> str:
    """The markdown table of docs/physics/sensitivity.md."""
    lines = ["| study | output | at | mean | std | 5% .. 95% | input | S1 [95%] | ST [95%] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for study, output, label, p in rows:
        q = p["quantile"].values
        low, high = q[0], q[-1]
        for i, name in enumerate(p.input_name.values):
            head = (f"| {study} | {output} | {label or '-'} | {float(p['mean']):.4g} | "
                    f"{float(p['std']):.3g} | {low:.4g} .. {high:.4g} "
                    if i == 0 else "| | | | | | ")
            lines.append(
                f"{head}| {name} | {float(p.S1[i]):.3f} [{float(p.S1_low[i]):.3f}, "
                f"{float(p.S1_high[i]):.3f}] | {float(p.ST[i]):.3f} [{float(p.ST_low[i]):.3f}, "
                f"{float(p.ST_high[i]):.3f}] |")
    return "\n".join(lines) + "\n"


def draw(rows, path: str) -> None:
    fig, axes = plt.subplots(1, len(rows), figsize=(3.2 * len(rows), 3.2), squeeze=False)
    for ax, (study, output, label, p) in zip(axes[0], rows):
        names = list(p.input_name.values)
        x = np.arange(len(names))
        for shift, index, colour in ((-0.18, "S1", "tab:blue"), (0.18, "ST", "tab:orange")):
            value = p[index].values
            error = np.vstack([value - p[f"{index}_low"].values, p[f"{index}_high"].values - value])
            ax.bar(x + shift, value, 0.34, yerr=np.abs(error), color=colour, capsize=3,
                   label=index)
        ax.set_xticks(x, names, rotation=45, ha="right")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylim(-0.2, 1.3)
        ax.set_title(f"{study}: {output}" + (f"\n{label}" if label else ""), fontsize=8)
    axes[0][0].set_ylabel("Sobol' index (95% bootstrap interval)")
    axes[0][0].legend(fontsize=7)
    save(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = figure_common.figure_parser(__doc__, [])
    parser.add_argument("results", nargs="+", help="results files of sampling studies")
    parser.add_argument("--outputs", default="",
                        help="comma-separated outputs to draw (default: every one)")
    args = figure_common.parse_arguments(parser, argv)
    wanted = set(filter(None, args.outputs.split(","))) or None
    rows = panels(args.results, wanted)
    if not rows:
        raise SystemExit("no output with Sobol' indices among the files")
    figure_common.write_figure(draw, args.output, "robustness", "indices", rows)
    text = table(rows)
    with open(f"{args.output}/robustness_table.md", "w") as f:
        f.write(text)
    print(f"{args.output}/robustness_table.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
