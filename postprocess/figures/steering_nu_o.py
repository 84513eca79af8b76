"""Figures of a passive projectile against the odd wall (configs/steering_nu_o.yaml; Fig. 4).

Usage::

    /usr/bin/python3 postprocess/figures/steering_nu_o.py results/steering_nu_o.h5 -o results/ \\
        --calibration results/odd_ratio.h5 --geometry results/wall_geometry.h5 \\
        --rayleigh results/rayleigh_growth.h5 --point-force results/point_force_field.h5

writes, named after the study,

``<study>_fig4b.png``  u_y of each hexagon at the deepest point of the impact, for the recorded
                       runs with kappa_a != 0 (Fig. 4b; kappa_a < 0: Extended Data Fig. 3b)
``<study>_fig4c.png``  the column average u_y(x, t) of the same runs (Fig. 4c)
``<study>_fig4d.png``  the mean shear strains (S1, S2) over time (Fig. 4d)
``<study>_fig4e.png``  the centre of vibration ell against nu^o, inset q~_x(nu^o) of the
                       Rayleigh wave (Fig. 4e), with ``--rayleigh``
``<study>_fig4f.png``  u_y of the point-force solution Eq. (5) and the surface slope at the
                       contact (Fig. 4f), with ``--point-force``
``<study>_fig4g.png``  the outgoing angle alpha against nu^o (Fig. 4g)

The nu^o axis is the calibration of the wall this study simulates (configs/odd_ratio.yaml:
the same 5 x 10 wall): the cubic nu^o = c1 r + c3 r^3, r = kappa_a/kappa, fitted to
``--calibration`` by figure_common.calibration_fit (the paper's procedure). The calibration file
must describe the same wall (rows, columns, bar length, stiffnesses), or the script stops:
nu^o depends on the wall's size (configs/odd_ratio_sizes.yaml; the bulk's slope is 0.5765,
the 5 x 10 wall's 0.6208), and the axis label names the wall. Without it the figures use the
wall_impact model's own nu_o observable (the calibration's exact tangent at each kappa_a); with
it both are compared and the largest difference is printed. Markers are coloured by the sign of
kappa_a, as in the paper.
"""

from __future__ import annotations

import os

import h5py
import numpy as np

from figure_common import (calibration_fit, figure_parser, missing, parse_arguments, png_path,
                           run, save)
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (axes_of, open_file, recorded_jobs,
                                          require_observables, wall_tables)

OBSERVABLES = ("nu_o", "deepest_time", "ell", "shear_loop_area", "alpha")
SERIES = ("hexagon_u_y", "column_u_y", "shear")

SIGN_COLOURS = {1: "tab:red", -1: "tab:blue", 0: "0.4"}


def sweep_values(f: h5py.File) -> np.ndarray:
    axes = axes_of(f)
    if axes != ["kappa_a"]:
        raise missing(f.filename, f"expected a sweep over kappa_a alone, got {axes or 'none'}")
    return f["kappa_a"][...]


def odd_ratio_axis(f: h5py.File, calibration: str | None) -> tuple[np.ndarray, str]:
    """nu^o of each job and a label saying where it comes from."""
    kappa_a = sweep_values(f)
    direct = f["nu_o"][...]
    if not calibration:
        return direct, r"$\nu^o$ (exact tangent of the S2 calibration)"
    with open_file(calibration) as g:
        for name in ("rows", "columns", "a", "kappa", "bond_stiffness"):
            if name in f.attrs and float(g.attrs[name]) != float(f.attrs[name]):
                raise missing(calibration, f"calibrates a wall with {name} = {g.attrs[name]}, "
                                           f"but {f.filename} simulates {name} = "
                                           f"{f.attrs[name]}: calibrate the wall the study "
                                           f"simulates")
    wall = f"{int(f.attrs['rows'])} x {int(f.attrs['columns'])} wall"
    c1, c3, rms = calibration_fit(calibration)
    r = kappa_a / float(f.attrs["kappa"])
    fitted = c1 * r + c3 * r**3
    print(f"nu^o = {c1:.4f} r {c3:+.4f} r^3 from {calibration} (rms {rms:.1e}); largest "
          f"difference from the per-job tangent: {np.nanmax(np.abs(fitted - direct)):.1e}")
    return fitted, (rf"$\nu^o = {c1:.3f}\,r {c3:+.3f}\,r^3$, $r = \kappa^a/\kappa$ "
                    rf"(S2 fit of this {wall})")


def odd_jobs(f: h5py.File) -> list[int]:
    """Recorded jobs with kappa_a != 0, kappa_a > 0 first (the main-text figure); each holds
    the series the figures draw."""
    kappa_a = sweep_values(f)
    recorded = recorded_jobs(f)
    if not recorded:
        raise missing(f.filename, "no recorded series (add `record: jobs: [...]` to the study)")
    for job in recorded:
        lacking = [s for s in SERIES if s not in f[f"series/job_{job}"]]
        if lacking:
            raise missing(f.filename, f"job {job} has no recorded series {', '.join(lacking)} "
                                      f"(list them under `record: series:`)")
    jobs = [j for j in recorded if kappa_a[j] != 0]
    return sorted(jobs, key=lambda j: -kappa_a[j]) or recorded


def title(f: h5py.File, job: int) -> str:
    return rf"$\kappa^a$ = {sweep_values(f)[job] * 1e3:+.1f} mN m/rad"


def fig4b(f: h5py.File, geometry: str | None, path: str) -> None:
    from matplotlib.patches import RegularPolygon

    if not geometry:
        print(f"{path}: skipped (needs --geometry for the hexagon centres)")
        return
    hexagons = wall_tables(geometry)["hexagons"]
    jobs = odd_jobs(f)
    fig, panels = plt.subplots(1, len(jobs), figsize=(6.2 * len(jobs), 3.4), squeeze=False)
    for ax, job in zip(panels[0], jobs):
        group = f[f"series/job_{job}"]
        time, u_y = group["time"][...], group["hexagon_u_y"][...]
        k = int(np.argmin(np.abs(time - f["deepest_time"][job])))
        scale = np.abs(u_y[k]).max()
        cmap = plt.get_cmap("RdBu_r")
        for x, y, u in zip(hexagons["x"], hexagons["y"], u_y[k]):
            ax.add_patch(RegularPolygon((x, y), 6, radius=0.075, edgecolor="k", lw=0.4,
                                        facecolor=cmap(0.5 + 0.5 * u / scale)))
        ax.autoscale_view()
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{title(f, job)}, t = {time[k]:.3f} s (deepest)")
        mappable = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(-scale, scale))
        fig.colorbar(mappable, ax=ax, label="u_y per hexagon (m)", shrink=0.8)
    save(fig, path)


def fig4c(f: h5py.File, geometry: str | None, path: str) -> None:
    jobs = odd_jobs(f)
    fig, panels = plt.subplots(1, len(jobs), figsize=(5.2 * len(jobs), 3.8), squeeze=False)
    for ax, job in zip(panels[0], jobs):
        group = f[f"series/job_{job}"]
        time, column = group["time"][...], group["column_u_y"][...]
        if geometry:
            centres = np.unique(np.round(wall_tables(geometry)["hexagons"]["x"], 9))
            x = centres - 0.5 * (centres[0] + centres[-1])
            xlabel = "x from the wall's centre (m)"
        else:
            x = np.arange(column.shape[1]) - 0.5 * (column.shape[1] - 1)
            xlabel = "column of hexagon centres (from the centre)"
        scale = np.abs(column).max()
        image = ax.pcolormesh(x, time, column, cmap="RdBu_r", vmin=-scale, vmax=scale,
                              shading="nearest")
        fig.colorbar(image, ax=ax, label="column average u_y (m)")
        ax.axvline(f["ell"][job], color="k", ls="--", lw=1,
                   label=rf"$\ell$ = {f['ell'][job]:+.3f} m")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("t (s)")
        ax.set_title(title(f, job))
        ax.legend(fontsize="small", loc="upper right")
    save(fig, path)


def fig4d(f: h5py.File, path: str) -> None:
    jobs = odd_jobs(f)
    fig, panels = plt.subplots(1, len(jobs), figsize=(4.6 * len(jobs), 4.2), squeeze=False)
    for ax, job in zip(panels[0], jobs):
        group = f[f"series/job_{job}"]
        time, shear = group["time"][...], group["shear"][...]
        points = ax.scatter(shear[:, 0], shear[:, 1], c=time, s=3, cmap="viridis")
        ax.plot(shear[:, 0], shear[:, 1], "-", color="0.6", lw=0.5, zorder=0)
        fig.colorbar(points, ax=ax, label="t (s)")
        ax.set_xlabel(r"$S_1 = u_{xy}$")
        ax.set_ylabel(r"$S_2 = (u_{yy} - u_{xx})/2$")
        ax.set_title(f"{title(f, job)}: loop area {f['shear_loop_area'][job]:+.2e}")
    save(fig, path)


def by_sign(ax, f: h5py.File, nu_o: np.ndarray, values: np.ndarray) -> None:
    sign = np.sign(sweep_values(f)).astype(int)
    for s, colour in SIGN_COLOURS.items():
        chosen = sign == s
        if chosen.any():
            label = {1: r"$\kappa^a > 0$", -1: r"$\kappa^a < 0$", 0: r"$\kappa^a = 0$"}[s]
            ax.plot(nu_o[chosen], values[chosen], "o", ms=5, color=colour, label=label)


def fig4e(f: h5py.File, nu_o: np.ndarray, label: str, rayleigh: str | None, path: str) -> None:
    fig, ax = plt.subplots(figsize=(5.6, 4.4))
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    by_sign(ax, f, nu_o, f["ell"][...])
    ax.set_xlabel(label)
    ax.set_ylabel(r"centre of vibration $\ell$ (m)")
    ax.set_title(f"{f.attrs['study']}: steering of the vibrations (Fig. 4e)")
    ax.legend(fontsize="small", loc="lower left")
    if rayleigh:
        require_observables(rayleigh, ("q_x",), "steering_nu_o.py (the inset)")
        with open_file(rayleigh) as g:
            inset = ax.inset_axes([0.62, 0.62, 0.35, 0.33])
            inset.plot(g["nu_o"][...], g["q_x"][...], "k-", lw=1)
            inset.axhline(0, color="k", lw=0.4)
            inset.set_xlabel(r"$\nu^o$", fontsize="small")
            inset.set_ylabel(r"$\tilde q_x$", fontsize="small")
            inset.tick_params(labelsize="x-small")
    save(fig, path)


def fig4f(point_force: str | None, path: str) -> None:
    if not point_force:
        print(f"{path}: skipped (needs --point-force)")
        return
    require_observables(point_force, ("u_y", "contact_tilt"), "steering_nu_o.py (Fig. 4f)")
    with open_file(point_force) as g:
        r, phi, u_y = g["r"][...], g["phi"][...], g["u_y"][...]
        tilt = g["contact_tilt"][...]
        nu_o = float(g.attrs["nu_o"])
    R, PHI = np.meshgrid(r, phi, indexing="ij")
    x, y = R * np.sin(PHI), -R * np.cos(PHI)
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    shifted = u_y - np.nanmax(u_y)  # Eq. (5) holds up to a rigid translation
    image = ax.pcolormesh(x, y, shifted, cmap="RdBu_r", shading="gouraud")
    fig.colorbar(image, ax=ax, label=r"$u_y$ up to a shift ($F/E$ = 1 m)")
    k = int(np.argmin(np.abs(r - 0.25 * r.max())))
    w = r[k]
    slope = tilt[k, 0]
    ax.plot([-w, w], [-slope * w, slope * w], "k--", lw=1.5,
            label=f"slope at the contact: {slope:+.2f} (over $|x| < {w:.2f}$)")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(rf"point force on an odd half plane, $\nu^o$ = {nu_o:g} (Fig. 4f)")
    ax.legend(fontsize="small", loc="lower right")
    save(fig, path)


def fig4g(f: h5py.File, nu_o: np.ndarray, label: str, path: str) -> None:
    fig, ax = plt.subplots(figsize=(5.6, 4.4))
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    by_sign(ax, f, nu_o, np.degrees(f["alpha"][...]))
    ax.set_xlabel(label)
    ax.set_ylabel(r"outgoing angle $\alpha$ from the vertical (deg, + towards +x)")
    ax.set_title(f"{f.attrs['study']}: steering of the projectile (Fig. 4g)")
    ax.legend(fontsize="small")
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [("results", "results file of configs/steering_nu_o.yaml")])
    parser.add_argument("--calibration", help="results file of configs/odd_ratio.yaml")
    parser.add_argument("--geometry", help="results file of configs/wall_geometry.yaml")
    parser.add_argument("--rayleigh", help="results file of configs/rayleigh_growth.yaml")
    parser.add_argument("--point-force", help="results file of configs/point_force_field.yaml")
    args = parse_arguments(parser, argv)
    require_observables(args.results, OBSERVABLES, "steering_nu_o.py")
    with open_file(args.results) as f:
        study = str(f.attrs["study"])
        nu_o, label = odd_ratio_axis(f, args.calibration)
        out = {name: png_path(args.output, study, name)
               for name in ("fig4b", "fig4c", "fig4d", "fig4e", "fig4f", "fig4g")}
        fig4b(f, args.geometry, out["fig4b"])
        fig4c(f, args.geometry, out["fig4c"])
        fig4d(f, out["fig4d"])
        fig4e(f, nu_o, label, args.rayleigh, out["fig4e"])
        fig4f(args.point_force, out["fig4f"])
        fig4g(f, nu_o, label, out["fig4g"])
    for path in out.values():
        if os.path.exists(path):
            print(path)


if __name__ == "__main__":
    run(main)
