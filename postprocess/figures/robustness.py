"""Sobol' indices with their bootstrap intervals of sampling studies' outputs (the paper study
of docs/physics/sensitivity.md#paper-study): one panel per output and grid point, S1 and ST per
input, and the table of docs/physics/sensitivity.md (mean, standard deviation, 5-95% range,
the indices with their intervals) as robustness_table.md beside the PNG.

Usage::

    robustness.py RESULTS.h5 [RESULTS.h5 ...] [-o DIR] [--outputs threshold,flux,alpha] \
        [--table NUMBERS.json]
    robustness.py --table docs/physics/sensitivity.json --doc docs/physics/sensitivity.md

The first form draws robustness_indices.png and writes robustness_table.md; with ``--table``
it also writes the numbers they are made of as JSON: per study its identity, its run, every
draw's inputs and outputs, the failed draws and the statistics of /sensitivity (the file
docs/physics/sensitivity.json is this of the three full runs). The second form rewrites the
page's generated block (the results table and what it means) from such a file.
"""

from __future__ import annotations

import json
import math
import sys
import textwrap
from datetime import datetime

import figure_common
from figure_common import plt, save

import numpy as np

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (open_file, open_results, read_sensitivity,
                                          read_threshold)

# What each grid point of /sensitivity/<output> holds, as the JSON keeps it.
STATISTICS = ("count", "mean", "mean_se", "std", "std_se", "variance", "probability", "quantile",
              "quantile_se")
INDICES = ("S1", "S1_low", "S1_high", "ST", "ST_low", "ST_high")


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _plain(values) -> list | float | None:
    """Numbers as JSON holds them: nested lists of floats, None for NaN."""
    array = np.asarray(values, dtype=float)
    if array.ndim == 0:
        return None if not math.isfinite(float(array)) else float(array)
    return [_plain(v) for v in array]


def sensitivity_outputs(path: str) -> list[str]:
    """The outputs a results file's /sensitivity group holds, in its order."""
    with open_file(path) as f:
        if "sensitivity" not in f:
            raise SystemExit(f"{path} has no /sensitivity group: run a study with a sample: "
                             "block and design: saltelli")
        return list(f["sensitivity"].keys())


def _draws(path: str, output: str) -> tuple[list, list[dict]]:
    """Every draw's value of `output` over (grid axes..., sample), and the draws that gave
    none (job or curve point, sample point, why)."""
    if output == "threshold":
        t = read_threshold(path)
        grid = [d for d in t["value"].dims if d != "sample"]
        value = t["value"].transpose(*grid, "sample")
        found = t["found"].transpose(*grid, "sample").values
        message = t["message"].transpose(*grid, "sample").values
    else:
        with open_results(path) as ds:
            grid = [d for d in ds[output].dims if d != "sample"]
            value = ds[output].transpose(*grid, "sample").load()
            found = (ds["status"].transpose(*grid, "sample") == 0).values
            message = ds["message"].transpose(*grid, "sample").values
    failed = [{"at": [int(i) for i in index[:-1]], "sample": int(index[-1]),
               "message": _text(message[index])} for index in np.argwhere(~found)
              for index in [tuple(index)]]
    return _plain(value.values), failed


def _statistics(path: str, output: str) -> list[dict]:
    """/sensitivity/<output> at each grid point: its axis values, moments, quantiles and (for
    a saltelli design) the indices with their intervals."""
    s = read_sensitivity(path, output)
    grid = [d for d in s["mean"].dims if d != "point"]
    stacked = s.stack(at=grid) if grid else s.isel(point=[0]).rename(point="at")
    points = []
    for k in range(stacked.sizes["at"]):
        p = stacked.isel(at=k)
        point = {"at": {d: float(p[d]) for d in grid},
                 "input_name": [_text(v) for v in p.input_name.values]}
        for name in STATISTICS + (INDICES if "S1" in s else ()):
            point[name] = _plain(p[name].values)
        point["count"] = int(p["count"])
        points.append(point)
    return points


def study_numbers(path: str, wanted: set[str] | None) -> dict:
    """One results file's numbers (the JSON's entry of its study)."""
    with open_file(path) as f:
        provenance = f["provenance"].attrs
        numbers = {"study": _text(f.attrs["study"]),
                   "study_sha256": _text(f.attrs["study_sha256"]),
                   "git_commit": _text(f.attrs["git_commit"]),
                   "run": {"started": _text(provenance["started"]),
                           "finished": _text(provenance["finished"]),
                           "threads": int(provenance["threads"])},
                   "sample": {"method": _text(f.attrs["sample_method"]),
                              "design": _text(f.attrs["sample_design"]),
                              "size": int(f.attrs["sample_size"]),
                              "seed": int(f.attrs["sample_seed"])},
                   "axes": {a: _plain(f[a][...]) for a in _text(f.attrs["axes"]).split()}}
        inputs = _text(f.attrs["sample_inputs"]).split()
        numbers["inputs"] = {name: _plain(f[name][...]) for name in inputs}
    numbers["outputs"] = {}
    for output in sensitivity_outputs(path):
        if wanted and output not in wanted:
            continue
        draws, failed = _draws(path, output)
        numbers["outputs"][output] = {"draws": draws, "failed": failed,
                                      "statistics": _statistics(path, output)}
    return numbers


def panels(numbers: dict) -> list[tuple[str, str, str, dict]]:
    """(study, output, grid point label, the point's statistics) of every panel with indices."""
    out = []
    for study in numbers["studies"]:
        for output, entry in study["outputs"].items():
            for point in entry["statistics"]:
                if "S1" not in point:
                    continue
                label = ", ".join(f"{d} = {v:.4g}" for d, v in point["at"].items())
                out.append((study["study"], output, label, point))
    return out


def table(rows: list[tuple[str, str, str, dict]]) -> str:
    """The markdown table of docs/physics/sensitivity.md."""
    lines = ["| study | output | at | mean | std | 5% .. 95% | input | S1 [95%] | ST [95%] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for study, output, label, p in rows:
        low, high = p["quantile"][0], p["quantile"][-1]
        for i, name in enumerate(p["input_name"]):
            head = (f"| {study} | {output} | {label or '-'} | {p['mean']:.4g} | "
                    f"{p['std']:.3g} | {low:.4g} .. {high:.4g} "
                    if i == 0 else "| | | | | | ")
            lines.append(
                f"{head}| {name} | {p['S1'][i]:.3f} [{p['S1_low'][i]:.3f}, "
                f"{p['S1_high'][i]:.3f}] | {p['ST'][i]:.3f} [{p['ST_low'][i]:.3f}, "
                f"{p['ST_high'][i]:.3f}] |")
    return "\n".join(lines) + "\n"


def draw(rows, path: str) -> None:
    fig, axes = plt.subplots(1, len(rows), figsize=(3.2 * len(rows), 3.2), squeeze=False)
    for ax, (study, output, label, p) in zip(axes[0], rows):
        names = p["input_name"]
        x = np.arange(len(names))
        for shift, index, colour in ((-0.18, "S1", "tab:blue"), (0.18, "ST", "tab:orange")):
            value = np.array(p[index])
            error = np.vstack([value - np.array(p[f"{index}_low"]),
                               np.array(p[f"{index}_high"]) - value])
            ax.bar(x + shift, value, 0.34, yerr=np.abs(error), color=colour, capsize=3,
                   label=index)
        ax.set_xticks(x, names, rotation=45, ha="right")
        ax.axhline(0, color="k", lw=0.5)
        # every bar and interval shown whole (a small design's intervals pass 1 and 0)
        ends = [v for k in INDICES for v in p[k] if v is not None]
        ax.set_ylim(min(-0.2, min(ends) - 0.05), max(1.3, max(ends) + 0.05))
        ax.set_title(f"{study}: {output}" + (f"\n{label}" if label else ""), fontsize=8)
    axes[0][0].set_ylabel("Sobol' index\n(95% bootstrap interval)")
    axes[0][0].legend(fontsize=7)
    save(fig, path)


# ---- the generated block of docs/physics/sensitivity.md -------------------------------------

BEGIN_MARK = "<!-- generated from sensitivity.json by postprocess/figures/robustness.py --doc -->"
END_MARK = "<!-- end of the generated results -->"
# The experiments' largest |kappa_a| (N m/rad), against which the threshold's range is read.
EXPERIMENTS_KAPPA_A = 22e-3


def by_study(numbers: dict) -> dict[str, dict]:
    return {s["study"]: s for s in numbers["studies"]}


def finite(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    return array[np.isfinite(array)]


def threshold_ratio(hopf: dict) -> np.ndarray:
    """kappa_a,c Q / kappa of every draw of the wheel's study: the constant c of rigid bars."""
    value = np.array(hopf["outputs"]["threshold"]["draws"], dtype=float)
    return value * np.array(hopf["inputs"]["Q"]) / np.array(hopf["inputs"]["kappa"])


def exponent(x: float) -> str:
    """x at one significant digit as the page writes it: 2e-6."""
    mantissa, power = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(power)}"


def index_of(point: dict, name: str) -> int:
    return point["input_name"].index(name)


def _run_seconds(study: dict) -> float:
    started, finished = (datetime.strptime(study["run"][k], "%Y-%m-%dT%H:%M:%SZ")
                         for k in ("started", "finished"))
    return (finished - started).total_seconds()


def _failures(study: dict, output: str) -> str:
    """What the page says of the draws that gave no value ("" when every draw gave one)."""
    failed = study["outputs"][output]["failed"]
    if not failed:
        return ""
    samples = sorted({f["sample"] for f in failed})
    bases = sorted({s // (2 + len(study["inputs"])) for s in samples})
    points = len(study["outputs"][output]["statistics"])
    everywhere = len(failed) == len(samples) * points
    plural = "s" if len(bases) > 1 else ""
    return (f" {len(failed)} runs gave no value (sample points "
            f"{', '.join(map(str, samples))}{' at every grid point' if everywhere else ''}, of "
            f"base point{plural} {', '.join(map(str, bases))}; the first says "
            f"\"{failed[0]['message']}\"): the base point{plural} left out of the indices, "
            f"the moments taken over the draws that gave a value.")


def meaning(numbers: dict) -> str:
    """What the three runs mean for the paper's claims, with their numbers."""
    studies = by_study(numbers)
    hopf, flux = studies["robustness_hopf"], studies["robustness_flux"]
    steering = studies["robustness_steering"]
    t = hopf["outputs"]["threshold"]["statistics"][0]
    ratio = threshold_ratio(hopf)
    c = float(np.mean(ratio))
    spread = float((ratio.max() - ratio.min()) / c)
    q, kappa = index_of(t, "Q"), index_of(t, "kappa")
    lines = [
        f"- **The wheel's threshold** is kappa_a,c = {1e3 * t['mean']:.2f}e-3 N m/rad with a "
        f"standard deviation of {1e3 * t['std']:.2f}e-3 ({100 * t['std'] / t['mean']:.1f}%); the "
        f"5-95% range {1e3 * t['quantile'][0]:.2f}e-3 .. {1e3 * t['quantile'][-1]:.2f}e-3 "
        f"straddles the experiments' largest |kappa_a| = 22e-3. Q explains "
        f"{100 * t['S1'][q]:.0f}% of the variance, kappa the rest ({100 * t['S1'][kappa]:.0f}%), "
        f"the motors' saturation, the mass and the arm nothing (exactly: every one of the "
        f"{ratio.size} draws has kappa_a,c = c kappa/Q with c = {c:.5f}, the draws' c varying "
        f"by {exponent(spread)}). Whether the paper's wheel at 22e-3 is beyond its threshold is "
        f"decided by the second digit of Q, which one decay fit gave."]
    f_entry = flux["outputs"]["flux"]
    axis = flux["axes"]["kappa_a"]
    plus = np.array(f_entry["draws"][axis.index(max(axis))], dtype=float)
    plus_point = next(p for p in f_entry["statistics"] if p["at"]["kappa_a"] > 0)
    g, m = index_of(plus_point, "Gamma"), index_of(plus_point, "vertex_mass")
    lines.append(
        f"- **The flux's sign** is robust: every one of the {finite(plus).size} draws at "
        f"kappa_a = +9.9e-3 that gave a value has Psi < 0 (at most {finite(plus).max():.2f} "
        f"rad/s) and every draw at -9.9e-3 its mirror image.{_failures(flux, 'flux')} Its size "
        f"varies by {100 * plus_point['std'] / abs(plus_point['mean']):.0f}% "
        f"({abs(plus_point['mean']):.2f} +- {plus_point['std']:.2f} rad/s), almost all from the "
        f"fitted damping Gamma (S1 = {plus_point['S1'][g]:.2f}, ST = {plus_point['ST'][g]:.2f}), "
        f"some from the vertex mass (ST = {plus_point['ST'][m]:.2f}); the fitted kappa, tau_max "
        f"and the arm do not matter.")
    s = steering["outputs"]["alpha"]["statistics"][0]
    alpha = finite(steering["outputs"]["alpha"]["draws"])
    m, tau = index_of(s, "vertex_mass"), index_of(s, "tau_max")
    lines.append(
        f"- **The steering angle** at +22e-3 keeps its sign in every one of the {alpha.size} "
        f"draws (alpha in {alpha.min():.3f} .. {alpha.max():.3f} rad, mean {s['mean']:.3f}, "
        f"{100 * s['std'] / abs(s['mean']):.0f}% spread). The vertex mass dominates (ST = "
        f"{s['ST'][m]:.2f} [{s['ST_low'][m]:.2f}, {s['ST_high'][m]:.2f}]: the intervals of "
        f"{steering['sample']['size']} base points are wide), tau_max comes second (ST = "
        f"{s['ST'][tau]:.2f} [{s['ST_low'][tau]:.2f}, {s['ST_high'][tau]:.2f}]) and interacts "
        f"(its S1 is negative, {s['S1'][tau]:.2f}, an estimator at small N); kappa, Q and the "
        f"arm do not matter. The sign of Fig. 4's steering is robust; its size is known to "
        f"about {100 * s['std'] / abs(s['mean']):.0f}% from the mass's one printed digit.")
    return "\n".join(textwrap.fill(line, 96, subsequent_indent="  ", break_long_words=False,
                                   break_on_hyphens=False) for line in lines)


def render_results(numbers: dict) -> str:
    """The generated block of docs/physics/sensitivity.md from the numbers of the three runs."""
    studies = numbers["studies"]
    runs = ", ".join(f"{s['study']} {_run_seconds(s):.0f} s" for s in studies)
    threads = sorted({s["run"]["threads"] for s in studies})
    commits = sorted({s["git_commit"] for s in studies})
    took = (f"The runs took {runs} (wall clock, {' or '.join(map(str, threads))} threads, "
            f"engine commit {', '.join(commits)}).")
    return "\n".join([
        BEGIN_MARK, "", textwrap.fill(took, 96, break_on_hyphens=False), "",
        table(panels(numbers)).rstrip("\n"), "",
        "What they mean for the paper's claims:", "",
        meaning(numbers), "", END_MARK])


def main(argv: list[str] | None = None) -> int:
    parser = figure_common.figure_parser(__doc__, [])
    parser.add_argument("results", nargs="*", help="results files of sampling studies")
    parser.add_argument("--outputs", default="",
                        help="comma-separated outputs to draw (default: every one)")
    parser.add_argument("--table", help="JSON of the numbers: written from the results files, "
                                        "or read with --doc")
    parser.add_argument("--doc", help="page whose generated block is rewritten from --table")
    args = figure_common.parse_arguments(parser, argv)
    if args.doc:
        if not args.table:
            raise SystemExit("--doc needs --table, the JSON to render")
        with open(args.table, encoding="utf-8") as f:
            figure_common.rewrite_block(args.doc, BEGIN_MARK, END_MARK,
                                        render_results(json.load(f)))
        return 0
    if not args.results:
        raise SystemExit("give the results files of sampling studies")
    wanted = set(filter(None, args.outputs.split(","))) or None
    numbers = {"studies": [study_numbers(path, wanted) for path in args.results]}
    rows = panels(numbers)
    if not rows:
        raise SystemExit("no output with Sobol' indices among the files")
    figure_common.write_figure(draw, args.output, "robustness", "indices", rows)
    text = table(rows)
    with open(f"{args.output}/robustness_table.md", "w") as f:
        f.write(text)
    print(f"{args.output}/robustness_table.md")
    if args.table:
        with open(args.table, "w", encoding="utf-8") as f:
            json.dump(numbers, f, indent=1)
            f.write("\n")
        print(args.table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
