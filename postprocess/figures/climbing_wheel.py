"""Figures of the climbing odd wheel (configs/climbing_wheel.yaml, configs/climbing_terrain.yaml;
docs/physics/climbing-wheel.md; paper Fig. 2d and Extended Data "Locomotion over complex
terrain").

Usage::

    /usr/bin/python3 postprocess/figures/climbing_wheel.py results/climbing_wheel.h5 -o results/
    /usr/bin/python3 postprocess/figures/climbing_wheel.py results/climbing_terrain.h5 -o results/
    /usr/bin/python3 postprocess/figures/climbing_wheel.py results/climbing_wheel.h5 \
        --rolling results/climbing_rolling.h5 --band results/climbing_band.h5 \
        --table docs/physics/climbing-wheel.json -o results/

The last form also writes ``climbing_wheel_starts.png`` (the speed with its standard error
against kappa_a at each angle, from rest and started rolling, with the onset from rest and the
sustained limit), and with ``--table FILE`` the numbers of the tables of
docs/physics/climbing-wheel.md#results as JSON (`--doc` rewrites the page's generated block
from such a file: ``--doc docs/physics/climbing-wheel.md --table FILE`` with no results
needed beyond the first argument, which may then be ``-``).

writes, named after the study,

``<study>_speed.png`` (a file that sweeps kappa_a)
    top: the speed of the centre of mass along the profile against kappa_a, one curve per
    profile angle, each point marked by the sense of the S1-S2 cycle (triangle down:
    clockwise, up: counter-clockwise, circle: not cycling), the located climbing threshold of
    each angle as a dashed line; middle: the true altitude gained per second; bottom: the
    speed against the profile angle, one curve per kappa_a.
``<study>_trajectory.png`` (recorded jobs)
    the profile and the path of the centre of mass of every recorded run, the path coloured by
    the phase of the cycle phi = atan2(S2, S1) (the cyclic colour map of the hexagon_cycle
    figure), the start marked, the hexagon drawn at its start; axes in the table plane
    (gravity g_eff along -y).

and prints the thresholds and the speeds.
"""

from __future__ import annotations

import json

import numpy as np

from figure_common import (figure_parser, missing, parse_arguments, rewrite_block, run, save,
                           write_figure)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend
from matplotlib.collections import LineCollection

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (job_parameters, open_refined, open_results,
                                          read_series, read_threshold, recorded_jobs,
                                          require_observables)

SENSE_MARKERS = {-1: "v", 1: "^", 0: "o"}
POINTS_PER_BUMP = 48  # as studies/climbing_wheel.cpp
OBSERVABLES = ("speed", "altitude_rate", "rotation_sense")


def profile_points(p: dict) -> np.ndarray:
    """The polyline of climbing_profile() (studies/climbing_wheel.cpp) for parameters p."""
    alpha = np.radians(p["profile_angle"])
    along = np.array([np.cos(alpha), np.sin(alpha)])
    normal = np.array([-np.sin(alpha), np.cos(alpha)])
    s = [-p["profile_behind"]]
    heights = [0.0]
    height, wavelength, start = p["terrain_height"], p["terrain_wavelength"], p["terrain_start"]
    if height > 0 and start < p["profile_ahead"]:
        step = wavelength / POINTS_PER_BUMP
        bumps = start + step * np.arange(0, int(np.ceil((p["profile_ahead"] - start) / step)))
        s += list(bumps)
        heights += list(height * np.sin(np.pi * (bumps - start) / wavelength) ** 2)
    s.append(p["profile_ahead"])
    heights.append(0.0)
    return np.outer(s, along) + np.outer(heights, normal)


def speed_figure(ds, path: str, out: str) -> None:
    fig, (top, middle, bottom) = plt.subplots(3, 1, figsize=(6.8, 9.0), layout="constrained")
    kappa_a = ds.kappa_a.values
    angles = ds.profile_angle.values if "profile_angle" in ds.speed.dims else [None]
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(angles)))
    try:
        threshold = read_threshold(path)
        located = threshold.value.where(threshold.found)
    except KeyError:
        located = None
    try:
        refined = open_refined(path)[1]
    except KeyError:  # no refine: block
        refined = None
    if refined is not None and refined.sizes.get("refined_job", 0) == 0:
        refined = None  # the refinement added no point
    any_threshold = False
    for angle, colour in zip(angles, colours):
        pick = {} if angle is None else {"profile_angle": angle}
        speed = ds.speed.sel(pick).values
        altitude = ds.altitude_rate.sel(pick).values
        sense = ds.rotation_sense.sel(pick).values
        label = "" if angle is None else f"{angle:g} deg"
        top.plot(kappa_a, 1e3 * speed, "-", color=colour, lw=0.9, label=label)
        middle.plot(kappa_a, 1e3 * altitude, "-", color=colour, lw=0.9)
        for code, marker in SENSE_MARKERS.items():
            chosen = sense == code
            top.plot(kappa_a[chosen], 1e3 * speed[chosen], marker, color=colour, ms=4)
            middle.plot(kappa_a[chosen], 1e3 * altitude[chosen], marker, color=colour, ms=4)
        if refined is not None:  # the refinement's points between the grid's
            rows = refined if angle is None else refined.where(
                refined.profile_angle == angle, drop=True)
            top.plot(rows.kappa_a.values, 1e3 * rows.speed.values, "x", color=colour, ms=3.5)
        if located is not None:
            at = float(located.sel(pick).values) if pick else float(located.values.ravel()[0])
            if np.isfinite(at):
                any_threshold = True
                top.axvline(at, color=colour, ls="--", lw=0.8)
                print(f"climbing threshold at {label}: kappa_a = {at:.4g} N m/rad")
    for code, marker in SENSE_MARKERS.items():
        top.plot([], [], marker, color="k", ms=4,
                 label={-1: "(S1, S2) clockwise", 1: "counter-clockwise", 0: "not cycling"}[code])
    if refined is not None:
        top.plot([], [], "x", color="k", ms=3.5, label="refined points")
    top.axhline(0, color="k", lw=0.5)
    top.set_ylabel("speed along the profile (mm/s)")
    top.set_xlabel("odd stiffness $\\kappa^a$ (N m/rad)")
    top.set_title(f"{ds.attrs['study']}: the odd wheel on the inclined profile"
                  + (" (dashed: climbing threshold)" if any_threshold else ""), fontsize="small")
    top.legend(fontsize="x-small", ncol=2)
    middle.axhline(0, color="k", lw=0.5)
    middle.set_ylabel("altitude gained (mm/s)")
    middle.set_xlabel("odd stiffness $\\kappa^a$ (N m/rad)")
    if angles[0] is not None:
        # A sequential map: every curve, the middle one too, stands out from the white.
        shades = plt.cm.plasma(np.linspace(0.0, 0.85, len(kappa_a)))
        for i, (k, colour) in enumerate(zip(kappa_a, shades)):
            bottom.plot(angles, 1e3 * ds.speed.isel(kappa_a=i).values, "o-", ms=3, lw=0.8,
                        color=colour, label=f"$\\kappa^a$ = {k:g}")
        bottom.axhline(0, color="k", lw=0.5)
        bottom.set_xlabel("profile angle (deg)")
        bottom.set_ylabel("speed along the profile (mm/s)")
        bottom.legend(fontsize="x-small", ncol=2)
    else:
        bottom.set_visible(False)
    save(fig, out, tight_layout=False)


def trajectory_figure(ds, path: str, out: str) -> None:
    jobs = recorded_jobs(path)
    fig, panels = plt.subplots(len(jobs), 1, figsize=(9.0, 2.6 * len(jobs) + 0.8),
                               squeeze=False, layout="constrained")
    lines = None
    for ax, job in zip(panels[:, 0], jobs):
        p = job_parameters(path, job)
        series = read_series(path, job)
        if "centre" not in series or "phase" not in series:
            raise missing(path, f"job {job} lacks the recorded series centre and phase (list "
                                f"them under `record: series:`)")
        centre, phase = series.centre.values, series.phase.values
        profile = profile_points(p)
        ax.fill_between(profile[:, 0], profile[:, 1], profile[:, 1].min() - 0.05,
                        color="0.85", lw=0)
        ax.plot(profile[:, 0], profile[:, 1], "k-", lw=0.8)
        points = centre.reshape(-1, 1, 2)
        segments = np.concatenate([points[:-1], points[1:]], axis=1)
        lines = LineCollection(segments, cmap="twilight", norm=plt.Normalize(-np.pi, np.pi),
                               lw=1.6)
        lines.set_array(np.angle(np.exp(1j * phase[:-1]) + np.exp(1j * phase[1:])))
        ax.add_collection(lines)
        # The regular hexagon at the start, centred on the first sample.
        a, alpha = p["a"], np.radians(p["profile_angle"])
        corners = centre[0] + a * np.column_stack(
            [np.cos(-np.pi / 2 - np.pi / 6 + alpha + np.arange(7) * np.pi / 3),
             np.sin(-np.pi / 2 - np.pi / 6 + alpha + np.arange(7) * np.pi / 3)])
        ax.plot(corners[:, 0], corners[:, 1], "-", color="0.4", lw=0.8)
        ax.plot(*centre[0], "ko", ms=3)
        x_low, x_high = min(centre[:, 0].min(), 0) - 0.15, centre[:, 0].max() + 0.15
        seen = profile[(profile[:, 0] > x_low) & (profile[:, 0] < x_high)]
        y_low = min(seen[:, 1].min() if len(seen) else 0, centre[:, 1].min()) - 0.03
        ax.set_xlim(x_low, x_high)
        ax.set_ylim(y_low, max(centre[:, 1].max(), seen[:, 1].max() if len(seen) else 0) + 0.12)
        ax.set_aspect("equal")
        row = ds.isel(dict(zip(ds.speed.dims, np.unravel_index(job, ds.speed.shape))))
        ax.set_title(f"$\\kappa^a$ = {p['kappa_a']:g} N m/rad, profile {p['profile_angle']:g} deg"
                     f", bumps {1e3 * p['terrain_height']:g} mm: speed "
                     f"{1e3 * float(row.speed):.3g} mm/s, altitude "
                     f"{1e3 * float(row.altitude_rate):.3g} mm/s", fontsize="small")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m), $g_{eff}$ along -y")
        print(f"job {job}: speed {float(row.speed):.4g} m/s, altitude rate "
              f"{float(row.altitude_rate):.4g} m/s, rotation sense {int(row.rotation_sense)}")
    bar = fig.colorbar(lines, ax=panels[:, 0].tolist(), shrink=0.8, ticks=[-np.pi, 0, np.pi])
    bar.ax.set_yticklabels(["$-\\pi$", "0", "$\\pi$"])
    bar.set_label("phase $\\varphi$ = atan2($S_2$, $S_1$)")
    save(fig, out, tight_layout=False)


BEGIN_MARK = ("<!-- generated from climbing-wheel.json by postprocess/figures/"
              "climbing_wheel.py --doc -->")
END_MARK = "<!-- end of the generated tables -->"


def _study_numbers(path: str, axes: tuple[str, ...]) -> dict:
    """Axis values, speed and its error (m/s), cycle sense and the threshold of one study."""
    out = {}
    with open_results(path) as ds:
        out["study"] = str(ds.attrs["study"])
        out["study_sha256"] = str(ds.attrs["study_sha256"])
        for axis in axes:
            out[axis] = [float(v) for v in ds[axis].values]
        for name in ("speed", "speed_error", "rotation_sense"):
            out[name] = np.asarray(ds[name].transpose(*axes).values).tolist()
    try:
        threshold = read_threshold(path)
    except KeyError:
        return out
    out["threshold"] = {name: [None if not np.isfinite(v) else float(v)
                               for v in np.ravel(threshold[name].values)]
                        for name in ("value", "bracket_lower", "bracket_upper")}
    return out


def table_numbers(rest: str, rolling: str, band: str) -> dict:
    return {"rest": _study_numbers(rest, ("profile_angle", "kappa_a")),
            "rolling": _study_numbers(rolling, ("profile_angle", "kappa_a")),
            "band": _study_numbers(band, ("contact_damping", "friction", "kappa_a"))}


def _speed(speed: float, error: float) -> str:
    return f"{1e3 * speed:.1f} ± {1e3 * error:.1f}"


def _threshold(numbers: dict, i: int) -> str:
    t = numbers["threshold"]
    if t["value"][i] is None:
        return "none in the bracket"
    return f"{t['value'][i]:.4f} ({t['bracket_lower'][i]:.4f}-{t['bracket_upper'][i]:.4f})"


def render_tables(numbers: dict) -> str:
    """The generated block of docs/physics/climbing-wheel.md from table_numbers()."""
    rest, rolling, band = numbers["rest"], numbers["rolling"], numbers["band"]
    lines = [BEGIN_MARK, "",
             "| profile angle | onset from rest: kappa_a (final bracket) | least kappa_a "
             "sustaining the climb once rolling (final bracket) |", "|---|---|---|"]
    for i, angle in enumerate(rest["profile_angle"]):
        lines.append(f"| {angle:g} deg | {_threshold(rest, i)} | {_threshold(rolling, i)} |")
    lines += ["", "Speed along the profile (mm/s, ± its batch-means standard error; 20 s "
              "window), from rest / started rolling:", ""]
    header = " | ".join(f"{k:g}" for k in rest["kappa_a"])
    lines += [f"| angle, start | {header} |", "|---" * (len(rest["kappa_a"]) + 1) + "|"]
    for i, angle in enumerate(rest["profile_angle"]):
        for name, study in (("rest", rest), ("rolling", rolling)):
            pairs = zip(study["speed"][i], study["speed_error"][i])
            cells = " | ".join(_speed(v, e) for v, e in pairs)
            lines.append(f"| {angle:g} deg, {name} | {cells} |")
    lines += ["", "The band at 5 deg from rest (speed in mm/s ± its standard error; "
              "configs/climbing_band.yaml):", ""]
    header = " | ".join(f"kappa_a = {k:g}" for k in band["kappa_a"])
    lines += [f"| c_c (N s/m), mu | {header} |", "|---" * (len(band["kappa_a"]) + 1) + "|"]
    for i, damping in enumerate(band["contact_damping"]):
        for j, mu in enumerate(band["friction"]):
            pairs = zip(band["speed"][i][j], band["speed_error"][i][j])
            cells = " | ".join(_speed(v, e) for v, e in pairs)
            lines.append(f"| {damping:g}, {mu:g} | {cells} |")
    lines += ["", END_MARK]
    return "\n".join(lines)


def starts_figure(numbers: dict, out: str) -> None:
    rest, rolling = numbers["rest"], numbers["rolling"]
    fig, ax = plt.subplots(figsize=(6.8, 4.4), layout="constrained")
    kappa_a = np.array(rest["kappa_a"])
    shown = kappa_a >= 0  # the mirror side (kappa_a < 0) rolls down fast: off the scale
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(rest["profile_angle"])))
    for i, (angle, colour) in enumerate(zip(rest["profile_angle"], colours)):
        for study, style, start in ((rest, "o-", "from rest"), (rolling, "s--", "rolling")):
            ax.errorbar(kappa_a[shown], 1e3 * np.array(study["speed"][i])[shown],
                        yerr=1e3 * np.array(study["speed_error"][i])[shown], fmt=style, ms=3.5,
                        lw=0.9,
                        capsize=2, color=colour, label=f"{angle:g} deg, {start}")
            value = study.get("threshold", {}).get("value", [None] * (i + 1))[i]
            if value is not None:
                ax.axvline(value, color=colour, ls=style[1:], lw=0.7)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("odd stiffness $\\kappa_a$ (N m/rad)")
    ax.set_ylabel("speed along the profile (mm/s)")
    ax.set_title("the odd wheel at calibrated values: onset from rest (solid) and the rolling "
                 "branch (dashed)", fontsize="small")
    ax.legend(fontsize="x-small", ncol=2)
    save(fig, out, tight_layout=False)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/climbing_wheel.yaml "
                                                 "or configs/climbing_terrain.yaml ('-' with "
                                                 "--doc alone)")])
    parser.add_argument("--rolling", help="results file of configs/climbing_rolling.yaml")
    parser.add_argument("--band", help="results file of configs/climbing_band.yaml")
    parser.add_argument("--table", help="JSON of the tables' numbers: written from the three "
                                        "results files, or read with --doc")
    parser.add_argument("--doc", help="page whose generated block is rewritten from --table")
    args = parse_arguments(parser, argv)
    if args.doc:
        with open(args.table, encoding="utf-8") as f:
            rewrite_block(args.doc, BEGIN_MARK, END_MARK, render_tables(json.load(f)))
        return
    require_observables(args.results, OBSERVABLES, "climbing_wheel.py")
    if args.rolling and args.band:
        numbers = table_numbers(args.results, args.rolling, args.band)
        write_figure(lambda out: starts_figure(numbers, out), args.output, "climbing_wheel",
                     "starts")
        if args.table:
            with open(args.table, "w", encoding="utf-8") as f:
                json.dump(numbers, f, indent=1)
                f.write("\n")
        print(render_tables(numbers))
    with open_results(args.results) as ds:
        study = str(ds.attrs["study"])
        if "kappa_a" in ds.speed.dims:
            write_figure(lambda out: speed_figure(ds, args.results, out), args.output, study,
                         "speed")
        if recorded_jobs(args.results):
            write_figure(lambda out: trajectory_figure(ds, args.results, out), args.output,
                         study, "trajectory")


if __name__ == "__main__":
    run(main)
