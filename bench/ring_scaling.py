"""Cost of one simulated second of a ring of N vertices (ring_impact), N = 12 ... 768.

Each run is one job of `oddsweep run` on one thread: the ring_impact model (studies/
ring_impact.cpp) with the paper's per-vertex values (a = 0.075 m, m = 0.2 kg, kappa =
20e-3 N m/rad, Gamma = 4e-3 N m s/rad, kappa_a = 9.9e-3 N m/rad) launched at 0.26 m/s at the
wall, integrated for t_end = 1 s at the model's default tolerances, with the engine's
automatic linear solver (KLU with AMD ordering from 16 unknowns: every ring here). Times, the
fastest of --repeat runs:
  wall  the sweep's own seconds (oddsweep's stderr: no start-up, study parsing or HDF5
        writing);
  cpu   user + system seconds of the `oddsweep run` process (getrusage of the child), less
        those of the same study run to t_end = 1 ms (one sample), before the ring reaches the
        wall (at 3.8 ms): start-up, parsing, KLU's analysis and the HDF5 file are fixed costs
        of ~60 ms that would otherwise flatten the fit. On this 2-core machine shared with
        other people's builds the wall time of a single-threaded run is inflated by whatever
        else runs (a factor of two at a load average of 7 was seen); the CPU time much less,
        so the fits are given for both.
  lin sol %  share of the wall time inside the linear solver (factorisations and solves of
        M = I - gamma J), as `oddsweep run` measures it in the run.
--perf adds one run of each N under `perf record` and gives the share of its samples in
libklu (refactorisation and triangular solves) and in CVODE's forming of M = I - gamma J
(SUNMatCopy, SUNMatScaleAddI, SUNMatZero); their seconds are those shares of the cpu time.

Exponents p of cost ~ N^p are least-squares fits over the rings of N >= 48 (at N = 12 the
fixed costs of a step, not N, dominate): total time per simulated second = time per step x
steps, so p_time = p_per_step + p_steps.

What is linear and what is not. The cost of a step is what the sparse Jacobian makes linear
(KLU's fill and flops are linear in N: a ring has no long-range coupling), and it is what the
requirement on the lattice studies is about. The number of steps per simulated second is not a
property of the solver but of this problem, and it grows weakly (p_steps ~ 0.16):
- Not the stiffness. The Jacobian's spectrum is bounded independently of N: its fastest
  eigenvalues are per-vertex quantities (bond stretching 2 sqrt(k/m) ~ 1.4e3 rad/s with its
  damping rate ~ 4 c_b/m, the wall spring and the regularised friction slope
  mu k_c f(delta) / (m v_s) of a touching vertex), which a larger ring has more of but no
  faster (Gershgorin: every row couples a vertex to at most its third neighbours). A larger
  ring adds slower modes (bending of a ring of radius ~ N a), which never limit a BDF step.
  Accordingly a free ring (launch_gap 1 m: no contact within the second) takes 6 to 8 steps
  per simulated second at every N.
- Not the setup. The tolerances are per component and the WRMS norm averages over the 4N
  components, so a larger state does not tighten them (rtol |x| even loosens the positions
  of a large ring's far vertices, which do nothing); there is no initial poke (the ring is
  an exact regular polygon translating at v0); launch gap and speed are the same for every
  N.
- The contacts. Every step of the run is spent on the impact (the free flight costs nothing,
  see above), and each vertex that reaches the wall switches its contact force on over the
  onset length eps (0.1 mm, about 0.4 ms at the wall): a transient that the step control must
  resolve, with a burst of small steps for the whole ring, since one step size serves every
  vertex. (With the former quadratic onset, whose f'' jumped, every touch also cost
  error-test failures: 990 at N = 768 against 384 with the smoothstep, the steps 11,071
  against 8,870, the exponent of the steps 0.16 either way: bench/README.md#contact-onset.)
  A larger ring is flatter (its k-th vertex from the bottom lies pi a k^2 / N above the lowest
  one), so more vertices reach the wall while the ring is stopped: vertices entering contact
  in the second (seen at the 5 ms samples) 9, 20, 37, 57 for N = 12, 48, 192, 768, about
  sqrt(N). Per vertex a larger ring is less eventful
  (0.75 to 0.07 touches per vertex), but with one global step size the steps follow the
  events of the whole ring. The same problem per vertex, with a cost linear in N, would need
  a multirate integrator or a ring that is not flatter when larger (which a ring of fixed a
  is not): so the setup is kept, the ring of N, and the step count is reported
  beside the time per step.

    /usr/bin/python3 bench/ring_scaling.py --build-dir build [--sizes 12,48,192,768]
        [--repeat 2] [--perf] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import re
import resource
import shutil
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
SIMULATED_SECONDS = 1.0
SAMPLE_DT = 0.005  # s: the model's default
FIXED_COST_T_END = 1e-3  # s: the ring is still in free flight (contact at 3.8 ms)
STUDY = """study: ring_scaling_{n}
model: ring_impact
parameters:
  N: {n}
  kappa_a: 9.9e-3
  v0: 0.26
integrator:
  t_end: {t_end!r}
  sample_dt: {sample_dt!r}
"""
SUMMARY = re.compile(r"1 jobs in ([0-9.]+) s.*solver: (\d+) steps, (\d+) rhs, (\d+) Jacobians, "
                     r"(\d+) error-test failures, ([0-9.]+) s in the linear solver")
# CVODE's forming of M = I - gamma J from the saved Jacobian at every linear setup.
FORMING_M = ("SUNMatCopy_Sparse", "SUNMatScaleAddI_Sparse", "SUNMatZero_Sparse")


def children_cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def oddsweep_run(binary: pathlib.Path, study: pathlib.Path, output: pathlib.Path,
                 prefix: list[str]) -> tuple[re.Match, float]:
    """One run; the parsed summary line and the CPU seconds of the process."""
    output.unlink(missing_ok=True)
    before = children_cpu_seconds()
    done = subprocess.run(prefix + [str(binary), "run", str(study), "-o", str(output),
                                    "--threads", "1"], capture_output=True, text=True, check=True)
    cpu = children_cpu_seconds() - before
    match = SUMMARY.search(done.stderr)
    if not match:
        sys.exit(f"unexpected output of oddsweep run:\n{done.stderr}")
    return match, cpu


def perf_shares(binary: pathlib.Path, study: pathlib.Path, output: pathlib.Path,
                tmp: pathlib.Path) -> dict:
    """Shares of one run's perf samples in libklu and in CVODE's forming of M."""
    data = tmp / "perf.data"
    oddsweep_run(binary, study, output, ["perf", "record", "-q", "-o", str(data), "--"])
    report = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--no-children",
                             "--sort", "dso,symbol", "-g", "none"], capture_output=True,
                            text=True, check=True).stdout
    klu = forming = 0.0
    for line in report.splitlines():
        fields = line.split()
        if len(fields) < 4 or not fields[0].endswith("%"):
            continue
        share = float(fields[0].rstrip("%")) / 100
        if fields[1].startswith("libklu"):
            klu += share
        elif fields[3] in FORMING_M:  # overhead, object, [.], symbol
            forming += share
    return {"klu_share": klu, "forming_M_share": forming}


def run_one(binary: pathlib.Path, n: int, repeat: int, perf: bool, tmp: pathlib.Path) -> dict:
    study = tmp / f"ring_scaling_{n}.yaml"
    study.write_text(STUDY.format(n=n, t_end=SIMULATED_SECONDS, sample_dt=SAMPLE_DT))
    fixed_study = tmp / f"ring_scaling_{n}_fixed.yaml"
    fixed_study.write_text(STUDY.format(n=n, t_end=FIXED_COST_T_END,
                                        sample_dt=FIXED_COST_T_END))
    output = tmp / f"ring_scaling_{n}.h5"
    wall = cpu = fixed_cpu = math.inf
    for _ in range(repeat):
        match, seconds = oddsweep_run(binary, study, output, [])
        wall = min(wall, float(match.group(1)))
        cpu = min(cpu, seconds)
        fixed_cpu = min(fixed_cpu, oddsweep_run(binary, fixed_study, output, [])[1])
    cpu -= fixed_cpu
    steps = int(match.group(2))
    row = {"N": n, "unknowns": 4 * n, "solver": "dense" if 4 * n < 16 else "sparse (KLU)",
           "wall_seconds_per_simulated_second": wall / SIMULATED_SECONDS,
           "cpu_seconds_per_simulated_second": cpu / SIMULATED_SECONDS,
           "fixed_cpu_seconds": fixed_cpu, "steps": steps,
           "rhs_evaluations": int(match.group(3)), "jacobian_evaluations": int(match.group(4)),
           "error_test_failures": int(match.group(5)),
           "linear_solver_share": float(match.group(6)) / wall,
           "wall_microseconds_per_step": 1e6 * wall / steps,
           "cpu_microseconds_per_step": 1e6 * cpu / steps}
    if perf:
        row.update(perf_shares(binary, study, output, tmp))
        row["klu_cpu_seconds"] = row["klu_share"] * (cpu + fixed_cpu)  # perf saw the whole run
    return row


def exponent(rows: list[dict], key: str) -> float:
    n = np.log([r["N"] for r in rows])
    t = np.log([r[key] for r in rows])
    return float(np.polyfit(n, t, 1)[0])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-dir", default=str(ROOT / "build"))
    parser.add_argument("--sizes", default="12,48,192,768", help="ring sizes (multiples of 4)")
    parser.add_argument("--repeat", type=int, default=2, help="runs of each; the fastest counts")
    parser.add_argument("--perf", action="store_true",
                        help="one more run of each under perf: the shares of KLU and of forming M")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    if args.perf and not shutil.which("perf"):
        sys.exit("--perf: no perf on PATH")
    binary = pathlib.Path(args.build_dir) / "oddsweep"
    sizes = [int(s) for s in args.sizes.split(",")]
    load_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        rows = [run_one(binary, n, args.repeat, args.perf, pathlib.Path(tmp)) for n in sizes]
    load_end = os.getloadavg()[0]
    fitted = [r for r in rows if r["N"] >= 48]
    fits = {}
    if len(fitted) >= 2:
        fits = {f"{clock}_{what}_exponent": exponent(fitted, key)
                for clock in ("wall", "cpu")
                for what, key in (("time", f"{clock}_seconds_per_simulated_second"),
                                  ("per_step", f"{clock}_microseconds_per_step"))}
        fits["steps_exponent"] = exponent(fitted, "steps")
        if args.perf:
            fits["klu_cpu_exponent"] = exponent(fitted, "klu_cpu_seconds")
    if args.json:
        print(json.dumps({"rows": rows, "fit_over_N_ge_48": fits,
                          "load_average": [load_start, load_end]}))
        return
    print(f"ring_impact, kappa_a = 9.9e-3 N m/rad, v0 = 0.26 m/s, {SIMULATED_SECONDS:g} "
          f"simulated second, 1 thread (fastest of {args.repeat}); load average "
          f"{load_start:.1f} at the start, {load_end:.1f} at the end")
    header = (f"{'N':>5} {'unknowns':>8} {'solver':>13} {'wall s':>8} {'cpu s':>8} {'steps':>6} "
              f"{'rhs':>6} {'Jac':>4} {'etf':>4} {'wall us/st':>10} {'cpu us/st':>9} "
              f"{'lin sol %':>9}")
    if args.perf:
        header += f" {'KLU %':>6} {'KLU s':>6} {'form M %':>8}"
    print(header)
    for r in rows:
        line = (f"{r['N']:5d} {r['unknowns']:8d} {r['solver']:>13} "
                f"{r['wall_seconds_per_simulated_second']:8.3f} "
                f"{r['cpu_seconds_per_simulated_second']:8.3f} {r['steps']:6d} "
                f"{r['rhs_evaluations']:6d} {r['jacobian_evaluations']:4d} "
                f"{r['error_test_failures']:4d} {r['wall_microseconds_per_step']:10.1f} "
                f"{r['cpu_microseconds_per_step']:9.1f} {100 * r['linear_solver_share']:9.1f}")
        if args.perf:
            line += (f" {100 * r['klu_share']:6.1f} {r['klu_cpu_seconds']:6.3f} "
                     f"{100 * r['forming_M_share']:8.1f}")
        print(line)
    if fits:
        print(f"least-squares exponents over N >= {fitted[0]['N']} (time ~ N^p), "
              f"time = per step + steps {fits['steps_exponent']:.2f}:")
        for clock in ("wall", "cpu"):
            print(f"  {clock:4s}: time {fits[f'{clock}_time_exponent']:.2f} = per step "
                  f"{fits[f'{clock}_per_step_exponent']:.2f} + steps "
                  f"{fits['steps_exponent']:.2f}")
        if args.perf:
            print(f"  KLU's cpu seconds: {fits['klu_cpu_exponent']:.2f}")


if __name__ == "__main__":
    main()
