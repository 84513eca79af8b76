"""Cost of one simulated second of a ring of N vertices (ring_impact), N = 12 ... 768.

Each run is one job of `oddsweep run` on one thread: the ring_impact model (studies/
ring_impact.cpp) with the paper's per-vertex values (a = 0.075 m, m = 0.2 kg, kappa =
20e-3 N m/rad, Gamma = 4e-3 N m s/rad, kappa_a = 9.9e-3 N m/rad) launched at 0.26 m/s at the
wall, integrated for t_end = 1 s at the model's default tolerances, with the engine's
automatic linear solver (dense LU below 64 unknowns, KLU above: every N > 12 here is
sparse). The time is the sweep's own (oddsweep's stderr: no start-up, study parsing or HDF5
writing), the fastest of --repeat runs.

The table gives the seconds per simulated second, the steps, and the microseconds per step,
and least-squares exponents p of time ~ N^p over the sparse rings (N >= 48). The cost of a
step is what the sparse Jacobian makes linear; the number of steps is physics: a larger ring
lands flatter (its lowest vertices lie R (2 pi k / N)^2 / 2 above the lowest one, R ~ N), so
more vertices touch the wall within the second, and each touch is a kink of the contact force
that the step control has to resolve.

    /usr/bin/python3 bench/ring_scaling.py --build-dir build [--sizes 12,48,192,768]
        [--repeat 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import re
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
SIMULATED_SECONDS = 1.0
STUDY = """study: ring_scaling_{n}
model: ring_impact
parameters:
  N: {n}
  kappa_a: 9.9e-3
  v0: 0.26
integrator:
  t_end: {t_end!r}
"""


def run_one(binary: pathlib.Path, n: int, repeat: int, tmp: pathlib.Path) -> dict:
    study = tmp / f"ring_scaling_{n}.yaml"
    study.write_text(STUDY.format(n=n, t_end=SIMULATED_SECONDS))
    output = tmp / f"ring_scaling_{n}.h5"
    best, steps = math.inf, 0
    for _ in range(repeat):
        output.unlink(missing_ok=True)
        done = subprocess.run([str(binary), "run", str(study), "-o", str(output), "--threads",
                               "1"], capture_output=True, text=True, check=True)
        match = re.search(r"1 jobs in ([0-9.]+) s.*solver: (\d+) steps", done.stderr)
        if not match:
            sys.exit(f"unexpected output of oddsweep run:\n{done.stderr}")
        best = min(best, float(match.group(1)))
        steps = int(match.group(2))
    return {"N": n, "unknowns": 4 * n, "solver": "dense" if 4 * n < 64 else "sparse (KLU)",
            "seconds_per_simulated_second": best / SIMULATED_SECONDS, "steps": steps,
            "microseconds_per_step": 1e6 * best / steps}


def exponent(rows: list[dict], key: str) -> float:
    n = np.log([r["N"] for r in rows])
    t = np.log([r[key] for r in rows])
    return float(np.polyfit(n, t, 1)[0])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-dir", default=str(ROOT / "build"))
    parser.add_argument("--sizes", default="12,48,192,768", help="ring sizes (multiples of 4)")
    parser.add_argument("--repeat", type=int, default=2, help="runs of each; the fastest counts")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    binary = pathlib.Path(args.build_dir) / "oddsweep"
    sizes = [int(s) for s in args.sizes.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        rows = [run_one(binary, n, args.repeat, pathlib.Path(tmp)) for n in sizes]
    sparse = [r for r in rows if r["solver"].startswith("sparse")]
    fits = {}
    if len(sparse) >= 2:
        fits = {"time_exponent": exponent(sparse, "seconds_per_simulated_second"),
                "per_step_exponent": exponent(sparse, "microseconds_per_step"),
                "steps_exponent": exponent(sparse, "steps")}
    if args.json:
        print(json.dumps({"rows": rows, "fit_over_sparse": fits}))
        return
    print(f"ring_impact, kappa_a = 9.9e-3 N m/rad, v0 = 0.26 m/s, {SIMULATED_SECONDS:g} "
          f"simulated second, 1 thread (fastest of {args.repeat})")
    print(f"{'N':>5} {'unknowns':>8} {'solver':>13} {'s per sim s':>12} {'steps':>7} "
          f"{'us/step':>8}")
    for r in rows:
        print(f"{r['N']:5d} {r['unknowns']:8d} {r['solver']:>13} "
              f"{r['seconds_per_simulated_second']:12.3f} {r['steps']:7d} "
              f"{r['microseconds_per_step']:8.1f}")
    if fits:
        print(f"least-squares exponents over N >= {sparse[0]['N']} (time ~ N^p): "
              f"time {fits['time_exponent']:.2f} = per step {fits['per_step_exponent']:.2f} "
              f"+ steps {fits['steps_exponent']:.2f}")


if __name__ == "__main__":
    main()
