"""Figures of the climbing odd wheel (configs/climbing_wheel.yaml, configs/climbing_terrain.yaml;
docs/physics/climbing-wheel.md; paper Fig. 2d and Extended Data "Locomotion over complex
terrain").

Usage::

    /usr/bin/python3 postprocess/figures/climbing_wheel.py results/climbing_wheel.h5 -o results/
    /usr/bin/python3 postprocess/figures/climbing_wheel.py results/climbing_terrain.h5 -o results/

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

import numpy as np

from figure_common import figure_parser, missing, parse_arguments, run, save, write_figure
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


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/climbing_wheel.yaml "
                                                 "or configs/climbing_terrain.yaml")])
    args = parse_arguments(parser, argv)
    require_observables(args.results, OBSERVABLES, "climbing_wheel.py")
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
