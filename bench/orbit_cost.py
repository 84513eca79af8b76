"""The hexagon's amplitude against kappa_a at Q = 2.6 two ways, side by side in one run of this
script (issue 23, section 5: the continuation in at most a tenth of the transients' CPU):

    transients    configs/hexagon_cycle.yaml at Q = 2.6 on its grid inside the branch's bounds
                  (kappa_a = 20e-3 .. 40e-3, step 1e-3: 21 jobs of 15 s each), the amplitude
                  read after the transient settles; no threshold, no records
    continuation  configs/hexagon_orbit.yaml's branch alone (orbit.jobs false, no records) with
                  `multipliers: none`: the threshold search, the branch from its Hopf point to
                  kappa_a = 40e-3 with a point landed on every grid value (its `grid: 1.0e-3`),
                  and the study's observables on every cycle (amplitude, motor work, regime, ...:
                  what hexagon_cycle's figure shows; its Floquet multipliers are not part of
                  that figure and are not formed); the study's sweep is one job
                  (kappa_a = 30e-3), counted in its CPU
    with multipliers  the same with the config's own `multipliers: every` (stability at every
                  point), for reference
    fixed part    the continuation's study without its orbit block: start-up, the threshold
                  search and the one grid job, the share of the continuation's CPU that is
                  not the branch's
    at the transients' tolerances  the continuation with the shooting's integrations at the
                  transients' own rtol and atol (1e-8, 1e-10: the integrator's defaults) and a
                  shooting tolerance of 1e-7, its accuracy taken as the others'
    whole figure  hexagon_cycle.yaml's own sweep (Q = 2.0, 2.6, 3.5, kappa_a = 0 .. 40e-3: 123
                  transients, with its threshold search) against one continuation run of its
                  three branches (a sweep over Q, bounds 0 .. 40e-3, a point on every 1e-3, the
                  three grid jobs at kappa_a = 30e-3): below a branch's Hopf point the rest
                  state is the figure's content (amplitude 0), as the threshold says; CPU only

All are whole `oddsweep run` commands on one thread (CPU = user + system of the child). The
accuracy of both is taken against a reference run (not timed): the orbit converged by shooting
at each grid value (hexagon_orbit's orbit stage at every job), whose amplitude is exact to its
shooting tolerance. The transients' error is their settled amplitude against it; the branch's
is its amplitude at the branch point landed on the grid value (a cubic through the four
nearest points, flagged, where none landed) against it. Grid values below the Hopf point (no
cycle) are left out of both.

    /usr/bin/python3 bench/orbit_cost.py [--build-dir build] [--json]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
GRID = [round(0.020 + 0.001 * k, 3) for k in range(21)]


def run(binary: Path, study: dict, folder: Path, name: str) -> tuple[float, float, Path]:
    config, out = folder / f"{name}.yaml", folder / f"{name}.h5"
    config.write_text(yaml.safe_dump(study, sort_keys=False))
    start, before = time.perf_counter(), os.times()
    done = subprocess.run([str(binary), "run", str(config), "-o", str(out), "--threads", "1"],
                          capture_output=True, text=True)
    wall, after = time.perf_counter() - start, os.times()
    if done.returncode != 0:
        sys.exit(f"{name}: oddsweep run failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.children_user - before.children_user +
           after.children_system - before.children_system)
    return cpu, wall, out


def studies() -> tuple[dict, dict, dict, dict, dict]:
    cycle = yaml.safe_load((ROOT / "configs/hexagon_cycle.yaml").read_text())
    cycle["sweep"] = {"Q": [2.6], "kappa_a": GRID}
    for key in ("record", "threshold"):
        cycle.pop(key, None)
    orbit = yaml.safe_load((ROOT / "configs/hexagon_orbit.yaml").read_text())
    orbit.pop("record", None)
    every = json.loads(json.dumps(orbit))
    every["sweep"] = {"kappa_a": [0.030]}
    every["orbit"]["jobs"] = False
    branch = json.loads(json.dumps(every))
    branch["orbit"]["continuation"]["multipliers"] = "none"
    fixed = json.loads(json.dumps(every))
    del fixed["orbit"]
    reference = json.loads(json.dumps(orbit))
    reference["sweep"] = {"kappa_a": GRID}
    del reference["orbit"]["continuation"]
    del reference["threshold"]
    return cycle, branch, every, fixed, reference


def at_transient_tolerances(branch: dict) -> dict:
    """The continuation with the shooting at the transients' integrator tolerances."""
    loose = json.loads(json.dumps(branch))
    loose["orbit"].update(rtol=1.0e-8, atol=1.0e-10, tolerance=1.0e-7)
    return loose


def whole_figure(branch: dict) -> tuple[dict, dict]:
    """hexagon_cycle's whole sweep and the continuation of its three branches."""
    cycle = yaml.safe_load((ROOT / "configs/hexagon_cycle.yaml").read_text())
    cycle.pop("record", None)
    three = json.loads(json.dumps(branch))
    three["constants"].pop("Q")
    three["sweep"] = {"Q": cycle["sweep"]["Q"], "kappa_a": [0.030]}
    three["orbit"]["continuation"]["bounds"] = [0.0, 0.04]
    return cycle, three


def cubic(x: np.ndarray, y: np.ndarray, at: float) -> float:
    """Lagrange's cubic through the four points of x (ascending) nearest to `at`."""
    k = int(np.clip(np.searchsorted(x, at) - 2, 0, len(x) - 4))
    xs, ys = x[k:k + 4], y[k:k + 4]
    total = 0.0
    for i in range(4):
        weight = np.prod([(at - xs[j]) / (xs[i] - xs[j]) for j in range(4) if j != i])
        total += weight * ys[i]
    return float(total)


def read_branch(path: Path) -> tuple[np.ndarray, np.ndarray, float]:
    """The branch's kappa_a and amplitude at its points, and its Hopf point."""
    with h5py.File(path) as f:
        p = np.asarray(f["orbit/branch/kappa_a"][0])
        amplitude = np.asarray(f["orbit/branch/observable_amplitude"][0])
        hopf = float(f["orbit/branch/hopf_kappa_a"][0])
    points = int(np.isfinite(p).sum())
    p, amplitude = p[:points], amplitude[:points]
    if np.any(np.diff(p) <= 0):
        sys.exit("the branch turns back in kappa_a: the grid values are not single-valued")
    return p, amplitude, hopf


def at_grid_value(p: np.ndarray, amplitude: np.ndarray, kappa_a: float) -> tuple[float, bool]:
    """The amplitude at the point landed on kappa_a (to rounding), else the cubic (False)."""
    landed = np.flatnonzero(np.abs(p - kappa_a) <= 1e-12 * max(abs(kappa_a), 1e-300))
    if landed.size:
        return float(amplitude[landed[0]]), True
    return cubic(p, amplitude, kappa_a), False


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build-dir", default="build")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    binary = ROOT / args.build_dir / "oddsweep"
    cycle, branch, every, fixed, reference = studies()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        t_cpu, t_wall, t_out = run(binary, cycle, folder, "transients")
        c_cpu, c_wall, c_out = run(binary, branch, folder, "continuation")
        f_cpu, _, _ = run(binary, fixed, folder, "fixed")
        e_cpu, _, e_out = run(binary, every, folder, "every")
        l_cpu, _, l_out = run(binary, at_transient_tolerances(branch), folder, "loose")
        figure_cycle, figure_branches = whole_figure(branch)
        ft_cpu, _, _ = run(binary, figure_cycle, folder, "figure_transients")
        fc_cpu, _, fc_out = run(binary, figure_branches, folder, "figure_continuation")
        with h5py.File(fc_out) as f:
            figure_points = int(np.isfinite(f["orbit/branch/kappa_a"][...]).sum())
        if not args.json:
            print(f"CPU: transients {t_cpu:.2f} s, continuation {c_cpu:.2f} s "
                  f"(ratio {c_cpu / t_cpu:.2f}); now the reference orbits", flush=True)
        _, _, r_out = run(binary, reference, folder, "reference")
        with h5py.File(t_out) as f:
            transient = np.asarray(f["amplitude"][...]).reshape(-1)
        with h5py.File(r_out) as f:
            converged = np.asarray(f["orbit/converged"][...]).reshape(-1).astype(bool)
            exact = np.asarray(f["orbit/observable_amplitude"][...]).reshape(-1)
        p, amplitude, hopf = read_branch(c_out)
        p_every, amplitude_every, _ = read_branch(e_out)
        p_loose, amplitude_loose, _ = read_branch(l_out)
    rows = []
    for k, kappa_a in enumerate(GRID):
        if kappa_a <= hopf or not converged[k] or kappa_a > p[-1] + 1e-12:
            continue
        value, landed = at_grid_value(p, amplitude, kappa_a)
        value_every, _ = at_grid_value(p_every, amplitude_every, kappa_a)
        value_loose, _ = at_grid_value(p_loose, amplitude_loose, kappa_a)
        rows.append({"kappa_a": kappa_a, "orbit": float(exact[k]),
                     "transient_error": float(transient[k] - exact[k]),
                     "branch_error": float(value - exact[k]), "landed": landed,
                     "every_error": float(value_every - exact[k]),
                     "loose_error": float(value_loose - exact[k])})
    report = {
        "transients": {"jobs": len(GRID), "cpu_s": t_cpu, "wall_s": t_wall},
        "continuation": {"branch_points": len(p), "cpu_s": c_cpu, "wall_s": c_wall},
        "with_multipliers": {"branch_points": len(p_every), "cpu_s": e_cpu},
        "at_transient_tolerances": {"branch_points": len(p_loose), "cpu_s": l_cpu},
        "whole_figure": {"transients": 3 * 41, "transients_cpu_s": ft_cpu,
                         "branch_points": figure_points, "continuation_cpu_s": fc_cpu,
                         "cpu_ratio": fc_cpu / ft_cpu},
        "fixed_part_cpu_s": f_cpu,
        "cpu_ratio": c_cpu / t_cpu, "cpu_ratio_with_multipliers": e_cpu / t_cpu,
        "fixed_part_ratio": f_cpu / t_cpu, "target_ratio": 0.1,
        "max_abs_transient_error": max(abs(r["transient_error"]) for r in rows),
        "max_abs_branch_error": max(abs(r["branch_error"]) for r in rows),
        "max_abs_branch_error_with_multipliers": max(abs(r["every_error"]) for r in rows),
        "cpu_ratio_at_transient_tolerances": l_cpu / t_cpu,
        "max_abs_branch_error_at_transient_tolerances": max(abs(r["loose_error"]) for r in rows),
        "grid_values_landed": sum(r["landed"] for r in rows), "grid_values": len(rows),
        "grid": rows,
    }
    if args.json:
        print(json.dumps(report, indent=1))
        return
    print(f"transients:   {len(GRID)} jobs, CPU {t_cpu:.2f} s (wall {t_wall:.2f} s)")
    print(f"continuation: {len(p)} branch points, CPU {c_cpu:.2f} s (wall {c_wall:.2f} s), of "
          f"which start-up, threshold and the grid job {f_cpu:.2f} s")
    print(f"with multipliers: {len(p_every)} branch points, CPU {e_cpu:.2f} s")
    verdict = "met" if report["cpu_ratio"] <= 0.1 else "missed"
    print(f"CPU ratio continuation / transients: {report['cpu_ratio']:.3f} (target <= 0.1: "
          f"{verdict}); with multipliers {report['cpu_ratio_with_multipliers']:.3f}; the fixed "
          f"part alone {report['fixed_part_ratio']:.3f}")
    print(f"at the transients' tolerances: CPU {l_cpu:.2f} s (ratio "
          f"{report['cpu_ratio_at_transient_tolerances']:.3f}), max |error| "
          f"{report['max_abs_branch_error_at_transient_tolerances']:.2e}")
    print(f"whole figure: 123 transients CPU {ft_cpu:.2f} s, three branches ({figure_points} "
          f"points) CPU {fc_cpu:.2f} s: ratio {report['whole_figure']['cpu_ratio']:.3f}")
    print("amplitude (rad) against the orbit converged at each grid value (* interpolated):")
    print(f"{'kappa_a':>8} {'orbit':>12} {'transient - orbit':>18} {'branch - orbit':>15}")
    for r in rows:
        print(f"{r['kappa_a']:8.3f} {r['orbit']:12.8f} {r['transient_error']:18.2e} "
              f"{r['branch_error']:15.2e}{'' if r['landed'] else ' *'}")
    print(f"max |error|: transients {report['max_abs_transient_error']:.2e}, branch "
          f"{report['max_abs_branch_error']:.2e} (with multipliers "
          f"{report['max_abs_branch_error_with_multipliers']:.2e}); "
          f"{report['grid_values_landed']} of {report['grid_values']} grid values landed")


if __name__ == "__main__":
    main()
