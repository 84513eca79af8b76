"""Figures of the odd wheel's limit cycle (configs/hexagon_cycle.yaml;
docs/physics/lattice.md#odd-wheel; paper Fig. 2c).

Usage::

    /usr/bin/python3 postprocess/figures/hexagon_cycle.py results/hexagon_cycle.h5 -o results/

writes, named after the study,

``<study>_cycle.png``
    the shear modes (S1, S2) of every recorded run from the poke on, the line coloured by the
    phase angle phi = atan2(S2, S1) as in Fig. 2c (a cyclic colour map), the start marked and
    the sense of rotation in the title: clockwise for kappa_a > 0
    (docs/physics/lattice.md#wave-sense).
``<study>_amplitude.png``
    top: the cycle amplitude A = sqrt(S1^2 + S2^2) against kappa_a, one curve per value of the
    other swept axis (the damping axis, e.g. the block's Q), markers by regime (rest, limit
    cycle, transient), the located threshold kappa_a,c of each curve as a dashed line;
    middle: the motors' work per cycle; bottom: the growth rate of the amplified shear wave at
    rest (line) and the rate fitted to the simulated linear motion (points).

and prints the thresholds. The file must sweep kappa_a, and at most one other axis.
"""

from __future__ import annotations

import numpy as np

from figure_common import (figure_parser, missing, parse_arguments, run, save, symbol,
                           write_figure)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend
from matplotlib.collections import LineCollection

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (open_results, read_series, read_threshold,
                                          recorded_jobs, require_observables)

REGIMES = {0: ("rest", "tab:blue", "o"), 1: ("limit cycle", "tab:red", "o"),
           2: ("transient", "tab:gray", "x")}
SENSES = {1: ", counter-clockwise", -1: ", clockwise", 0: ""}
SWEPT = "kappa_a"
AMPLITUDE_OBSERVABLES = ("amplitude", "regime", "motor_work", "linear_growth_rate",
                         "fitted_growth_rate")
CYCLE_OBSERVABLES = ("amplitude", "regime", "rotation_sense")


def curves(ds):
    """(name of the other axis or None, its values or [None]) of a sweep over kappa_a."""
    if SWEPT not in ds.amplitude.dims:
        raise missing(ds.attrs.get("study", "?"), f"this figure needs a sweep over {SWEPT}, "
                      f"got axes {list(ds.amplitude.dims)}")
    others = [d for d in ds.amplitude.dims if d != SWEPT]
    if len(others) > 1:
        raise missing(ds.attrs["study"], f"at most one axis besides {SWEPT}, got {others}")
    if not others:
        return None, [None]
    return others[0], list(ds[others[0]].values)


def select(array, axis, value):
    """The slice of a per-job array at one value of the other axis (all of it without one)."""
    return array if axis is None else array.sel({axis: value})


def label_of(axis, value) -> str:
    return "" if axis is None else f"{symbol(axis)} = {value:g}"


def thresholds(path: str, axis, values) -> dict:
    """kappa_a,c per value of the other axis (NaN where none was found); {} without a search."""
    try:
        found = read_threshold(path)
    except KeyError:
        return {}
    if found.attrs["parameter"] != SWEPT:
        return {}
    located = found.value.where(found.found)
    if axis is None:
        return {None: float(located.values.ravel()[0])}
    return {v: float(located.sel({axis: v})) for v in values}


def amplitude_figure(ds, critical: dict, out: str) -> None:
    axis, values = curves(ds)
    fig, (top, middle, bottom) = plt.subplots(
        3, 1, figsize=(6.8, 8.4), sharex=True, layout="constrained",
        gridspec_kw={"height_ratios": [3, 2, 2]})
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(values)))
    kappa_a = ds[SWEPT].values
    for value, colour in zip(values, colours):
        name = label_of(axis, value)
        amplitude = select(ds.amplitude, axis, value).values
        regime = select(ds.regime, axis, value).values
        top.plot(kappa_a, amplitude, "-", color=colour, lw=0.8, label=name or None)
        for code, (regime_name, regime_colour, marker) in REGIMES.items():
            chosen = regime == code
            if chosen.any():
                top.plot(kappa_a[chosen], amplitude[chosen], marker, ms=3.5, color=regime_colour,
                         mfc="none" if code == 0 else regime_colour)
        middle.plot(kappa_a, 1e3 * select(ds.motor_work, axis, value).values, "o-", ms=2.5,
                    color=colour, lw=0.8)
        bottom.plot(kappa_a, select(ds.linear_growth_rate, axis, value).values, "-",
                    color=colour, lw=1)
        bottom.plot(kappa_a, select(ds.fitted_growth_rate, axis, value).values, "o", ms=3,
                    mfc="none", color=colour)
        at = critical.get(value, np.nan)
        if np.isfinite(at):
            for ax in (top, middle, bottom):
                ax.axvline(at, color=colour, ls="--", lw=0.9)
            # Left of its line, low: where the curves below the threshold lie at rest.
            top.annotate(f"$\\kappa^a_c$ = {at:.6g}", (at, 0.14), rotation=90,
                         xycoords=("data", "axes fraction"), xytext=(-2, 0),
                         textcoords="offset points", fontsize="x-small", color=colour,
                         va="bottom", ha="right")
    for code, (regime_name, regime_colour, marker) in REGIMES.items():
        top.plot([], [], marker, color=regime_colour, mfc="none" if code == 0 else regime_colour,
                 label=regime_name)
    top.set_ylabel("cycle amplitude A (rad)")
    top.set_title(f"{ds.attrs['study']}: the odd wheel's S1-S2 cycle")
    top.legend(fontsize="small", loc="upper left")
    middle.set_ylabel("motor work per cycle (mJ)")
    bottom.axhline(0, color="k", lw=0.5)
    bottom.plot([], [], "k-", label="Re $\\lambda$ of the amplified shear wave")
    bottom.plot([], [], "ko", mfc="none", label="fitted to the simulated linear motion")
    bottom.set_ylabel("growth rate at rest (1/s)")
    bottom.set_xlabel(f"odd stiffness $\\kappa^a$ ({ds[SWEPT].attrs.get('units', '')})")
    bottom.legend(fontsize="small", loc="upper left")
    save(fig, out, tight_layout=False)


def cycle_figure(ds, path: str, out: str) -> None:
    jobs = recorded_jobs(path)
    if not jobs:
        raise missing(path, "no recorded series (add `record: jobs: [...]` to the study)")
    fig, panels = plt.subplots(1, len(jobs), figsize=(4.3 * len(jobs), 4.6), squeeze=False,
                               layout="constrained")
    dims = ds.amplitude.dims
    for ax, job in zip(panels[0], jobs):
        index = dict(zip(dims, np.unravel_index(job, ds.amplitude.shape)))
        row = ds.isel(index)
        series = read_series(path, job)
        if "shear" not in series:
            raise missing(path, f"job {job} has no recorded series 'shear' (list it under "
                                f"`record: series:`)")
        shear = series.shear.values
        s1, s2 = shear[:, 0], shear[:, 1]
        phase = np.arctan2(s2, s1)
        points = np.column_stack([s1, s2]).reshape(-1, 1, 2)
        segments = np.concatenate([points[:-1], points[1:]], axis=1)
        lines = LineCollection(segments, cmap="twilight", norm=plt.Normalize(-np.pi, np.pi),
                               lw=1.2)
        # Each segment takes the circular mean of its ends' phases (no jump across +-pi).
        lines.set_array(np.angle(np.exp(1j * phase[:-1]) + np.exp(1j * phase[1:])))
        ax.add_collection(lines)
        ax.plot(s1[0], s2[0], "ko", ms=4, label="poke")
        reach = 1.15 * max(np.hypot(s1, s2).max(), 1e-12)
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ax.set_xlabel("$S_1$ (rad)")
        ax.set_ylabel("$S_2$ (rad)")
        regime = REGIMES.get(int(row.regime), ("?",))[0]
        sense = SENSES.get(int(row.rotation_sense), "")
        where = ", ".join(f"{symbol(d)} = {float(row[d]):g}" for d in dims)
        ax.set_title(f"{where}\n{regime}{sense}, A = {float(row.amplitude):.3g} rad",
                     fontsize="small")
        ax.legend(fontsize="small", loc="upper right")
    bar = fig.colorbar(lines, ax=panels[0].tolist(), shrink=0.8, ticks=[-np.pi, 0, np.pi])
    bar.ax.set_yticklabels(["$-\\pi$", "0", "$\\pi$"])
    bar.set_label("phase $\\varphi$ = atan2($S_2$, $S_1$)")
    save(fig, out, tight_layout=False)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/hexagon_cycle.yaml")])
    args = parse_arguments(parser, argv)
    require_observables(args.results, sorted(set(AMPLITUDE_OBSERVABLES + CYCLE_OBSERVABLES)),
                        "hexagon_cycle.py")
    with open_results(args.results) as ds:
        axis, values = curves(ds)
        critical = thresholds(args.results, axis, values)
        for value, at in critical.items():
            where = label_of(axis, value)
            print(f"threshold {SWEPT},c = {at:.10g} N m/rad" + (f" at {where}" if where else ""))
        study = str(ds.attrs["study"])
        for suffix, draw in (("cycle", lambda out: cycle_figure(ds, args.results, out)),
                             ("amplitude",
                              lambda out: amplitude_figure(ds, critical, out))):
            write_figure(draw, args.output, study, suffix)


if __name__ == "__main__":
    run(main)
