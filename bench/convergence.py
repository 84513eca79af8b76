"""Convergence of the lattice studies' observables in the integrator's tolerance.

For each lattice config, a share of its jobs (`--shard 0/n`: jobs 0, n, 2n, ...) is run by
`oddsweep run` at the config's own rtol times 1000, 100, 10, 1 and at a reference two decades
tighter than the config's (atol scaled with rtol, so atol/rtol stays the config's). For each
tolerance the table gives the CPU time of the command (user + system: the machine is shared,
wall time is not a measure), the solver's steps, and for every observable the largest
deviation from the reference over the jobs run, absolute and relative to the observable's
largest magnitude in the reference. The verdict per tolerance: every observable a known-answer
test asserts (ASSERTED below, with the test it comes from) within a tenth of that test's
tolerance, and the loosest tolerance from which on every tighter one keeps that.

Most of the asserted tolerances are mirror symmetries (the job at -kappa_a against the job at
+kappa_a, relative 1e-6): a deviation d from the converged value bounds the mirror error by
2 d, so the budget is a tenth of it on d. Observables that vanish by symmetry on the
kappa_a = 0 jobs (the flux, p_x, the spin) are judged there by their absolute value against a
tenth of their tests' bound (ZERO).

    /usr/bin/python3 bench/convergence.py [--build-dir build] [--threads 2]
                                          [--configs hexagon_cycle,flux_kappa_a,...]
"""

import argparse
import math
import re
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import h5py
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
# config: the share of jobs run (every n-th), so that the reference stays within minutes
CONFIGS = {"hexagon_cycle": 8, "flux_kappa_a": 5, "rebound_momenta": 11, "steering_nu_o": 5}
SCALES = (1000.0, 100.0, 10.0, 1.0)
REFERENCE_SCALE = 0.01
# config: {observable: relative budget (a tenth of its test's tolerance; the test)}
ASSERTED = {
    "hexagon_cycle": {  # tests/studies/test_hexagon_wheel.cpp, mirror and cycle checks
        "amplitude": 1e-7, "period": 1e-7, "motor_work": 1e-7, "linear_growth_rate": 1e-10,
        "phase_velocity": 1e-6},
    "flux_kappa_a": {  # tests/postprocess/test_flux_kappa_a.py, mirror symmetry rtol 1e-6
        "flux": 1e-7, "px_out_over_py_in": 1e-7, "py_out_over_py_in": 1e-7},
    "rebound_momenta": {  # tests/postprocess/test_rebound_momenta.py, atol 1e-6 x scale
        "px_out_over_py_in": 1e-7, "py_out_over_py_in": 1e-7},
    "steering_nu_o": {  # tests/studies/test_wall_configs.cpp, mirror rtol 1e-6
        "alpha": 1e-7, "ell": 1e-7, "spin": 1e-7, "shear_loop_area": 1e-7},
}
# {observable: absolute budget on the kappa_a = 0 jobs}: a tenth of |flux| < 1e-9 and
# |px| < 1e-11 (test_flux_kappa_a.py, test_rebound_momenta.py), |spin_out| < 1e-10
# (test_ring_impact.cpp)
ZERO = {"flux": 1e-10, "px_out_over_py_in": 1e-12, "spin_out": 1e-11}
INTEGRATOR = re.compile(r"integrator \S+ \(\S+\), rtol ([^,\s]+), atol ([^,\s]+)")
SUMMARY = re.compile(r"solver: (\d+) steps")


def integrator_of(binary, study):
    run = subprocess.run([str(binary), "run", str(study), "--dry-run"], capture_output=True,
                         text=True, check=True)
    m = INTEGRATOR.search(run.stdout)
    return float(m.group(1)), float(m.group(2))


def run_variant(binary, config, folder, shard, rtol, atol, threads, method=None):
    """One share of the config's jobs at (rtol, atol) and, if given, another method."""
    study = yaml.safe_load(config.read_text())
    study.pop("output", None)
    study.pop("record", None)
    study.setdefault("integrator", {}).update(rtol=rtol, atol=atol)
    if method:
        study["integrator"]["method"] = method
    axes = set(study["sweep"])
    name = f"{config.stem}_{rtol:.0e}{'_' + method if method else ''}"
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    out = folder / f"{name}.h5"
    time_file = folder / "time"
    run = subprocess.run(["/usr/bin/time", "-f", "%U %S", "-o", str(time_file), str(binary),
                          "run", str(path), "-o", str(out), "--threads", str(threads),
                          "--shard", f"0/{shard}"], capture_output=True, text=True, cwd=ROOT)
    if run.returncode != 0:
        sys.exit(f"{path}: oddsweep run failed ({run.returncode}):\n{run.stderr}")
    user, system = map(float, time_file.read_text().split()[-2:])
    steps = int(SUMMARY.search(run.stderr).group(1))
    with h5py.File(out) as f:
        status = f["status"][...]
        values = {name: ds[...] for name, ds in f.items()
                  if isinstance(ds, h5py.Dataset) and ds.shape == status.shape and
                  ds.dtype.kind == "f" and name not in axes}
        # the kappa_a = 0 jobs, on the sweep's grid (axes in the sweep's order)
        grid = np.meshgrid(*(f[a][...] for a in study["sweep"]), indexing="ij")
        activity = [g for a, g in zip(study["sweep"], grid) if a.startswith("kappa_a")]
        kappa_a = activity[0].reshape(status.shape) if activity else None
    return {"cpu": user + system, "steps": steps, "ran": status == 0, "values": values,
            "kappa_a": kappa_a}


def deviations(run, reference):
    rows = {}
    mask = run["ran"] & reference["ran"]
    for name, ref in reference["values"].items():
        if name not in run["values"]:
            continue
        a, b = run["values"][name][mask], ref[mask]
        finite = np.isfinite(a) & np.isfinite(b)
        if not finite.any():
            continue
        scale = np.abs(b[finite]).max()
        dev = np.abs(a[finite] - b[finite]).max()
        rows[name] = (dev, dev / scale if scale > 0 else (0.0 if dev == 0 else math.inf))
    zero = {}
    if run["kappa_a"] is not None:
        at_zero = mask & (np.abs(run["kappa_a"]) < 1e-15)
        if at_zero.any():
            zero = {n: np.abs(run["values"][n][at_zero]).max() for n in ZERO
                    if n in run["values"]}
    return rows, zero


def command_line(doc):
    """The options of this script and of bench/integrators.py, and the oddsweep binary."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--build-dir", default=str(ROOT / "build"))
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--configs", default=",".join(CONFIGS))
    args = parser.parse_args()
    return args, Path(args.build_dir).resolve() / "oddsweep"


def worst_asserted(name, rows):
    """The asserted observable of config `name` furthest over its budget, and that ratio."""
    ratios = {n: rows[n][1] / b for n, b in ASSERTED[name].items() if n in rows}
    worst = max(ratios, key=ratios.get)
    return worst, ratios[worst]


def main():
    args, binary = command_line(__doc__)
    print(f"convergence in rtol (bench/convergence.py): CPU seconds of the whole command "
          f"(user + system), {args.threads} threads; deviation from the reference at "
          f"{REFERENCE_SCALE:g} x the config's rtol, relative to the observable's largest value; "
          f"budgets: a tenth of the tests' tolerances (asserted observables marked *)")
    with tempfile.TemporaryDirectory(prefix="oddsweep-convergence-") as tmp:
        folder = Path(tmp)
        for name in args.configs.split(","):
            config = ROOT / "configs" / f"{name}.yaml"
            shard = CONFIGS[name]
            rtol0, atol0 = integrator_of(binary, config)
            reference = run_variant(binary, config, folder, shard, rtol0 * REFERENCE_SCALE,
                                    atol0 * REFERENCE_SCALE, args.threads)
            print(f"\n{name}: jobs 0, {shard}, {2 * shard}, ... ({int(reference['ran'].sum())} "
                  f"run), config rtol {rtol0:g}, atol {atol0:g}; reference rtol "
                  f"{rtol0 * REFERENCE_SCALE:g}: {reference['cpu']:.1f} s CPU, "
                  f"{reference['steps']} steps")
            header = f"  {'rtol':>8}{'CPU s':>8}{'steps':>9}{'worst asserted / budget':>26}" \
                     f"{'ratio':>9}{'kappa_a = 0 / budget':>24}  verdict"
            print(header)
            verdicts = []
            for scale in SCALES:
                run = run_variant(binary, config, folder, shard, rtol0 * scale, atol0 * scale,
                                  args.threads)
                rows, zero = deviations(run, reference)
                budgets = ASSERTED[name]
                worst, worst_ratio = worst_asserted(name, rows)
                zero_ratios = {n: v / ZERO[n] for n, v in zero.items()}
                worst_zero = max(zero_ratios, key=zero_ratios.get) if zero_ratios else None
                ok = worst_ratio <= 1 and (worst_zero is None or zero_ratios[worst_zero] <= 1)
                verdicts.append((rtol0 * scale, ok))
                zero_text = f"{worst_zero} {zero_ratios[worst_zero]:.2g}" if worst_zero else "-"
                print(f"  {rtol0 * scale:8.0e}{run['cpu']:8.1f}{run['steps']:9d}"
                      f"{worst:>26}{worst_ratio:9.2g} {zero_text:>23}  "
                      f"{'within' if ok else 'OUT'}")
                detail = ", ".join(f"{n}{'*' if n in budgets else ''} {r[1]:.0e}"
                                   for n, r in sorted(rows.items()))
                print(textwrap.fill(detail, width=100, initial_indent=" " * 12,
                                    subsequent_indent=" " * 12))
            # the loosest rtol from which on every tighter one is within the budget too
            loosest = None
            for rtol, ok in reversed(verdicts):
                if not ok:
                    break
                loosest = rtol
            print(f"  loosest rtol within the budget: {loosest:g}" if loosest else
                  "  no tolerance tried is within the budget")


if __name__ == "__main__":
    main()
