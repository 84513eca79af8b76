"""scripts/bench's driver: every benchmark of bench/README.md in one run, one table.

The same sweep (a study of the odd block, by default configs/hopf_xi.yaml: 401 jobs, xi in
[0, 2]) is run by
  * `oddsweep run` itself on 1 and 2 threads, with the study's method (`auto`: Boost.Odeint's
    dopri5 on a fixed-size state) and with `method: arkode_erk` (ARKODE's Dormand-Prince, the
    engine's method for the odd block before): the sweep's seconds as the command prints
    them, and the whole command's wall time split into sweep, journal, threshold search,
    start-up and the results file;
  * bench_bare_sundials: the same ARKODE calls written by hand, without the engine (and once
    with SUNDIALS' fused vector operations, which the engine does not enable);
  * bench_odeint: Boost.Odeint's Dormand-Prince with dense output (and once at a tolerance
    scaled to match the engine's error);
  * scipy's solve_ivp (RK45, DOP853, LSODA) on a few jobs, the fastest then on jobs spread over
    the sweep, extrapolated per simulation (and once at error-matched tolerances);
all with the study's tolerances. Each C++ sweep is run --repeat times, interleaved, and the
fastest run counts. The state at t_end of a few jobs is compared with a reference at rtol
1e-13; instructions per step come from callgrind on one job; memory from the peak RSS of
`oddsweep run` on N and 10 N jobs of a short variant of the study.

Only for studies of the odd block with one sweep axis: the scipy side has its own copy of the
model's equations, and the variants of the study are made by replacing its sweep.
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import h5py

ROOT = Path(__file__).resolve().parent.parent
# Where along the sweep (fractions of the job range) the jobs of each check sit. For hopf_xi:
# xi = 0.9, 1.0, 1.1, 1.2, 1.6, 2.0 (a decay, the threshold, four limit cycles); 1.5.
ACCURACY_FRACTIONS = (0.45, 0.5, 0.55, 0.6, 0.8, 1.0)
CALLGRIND_FRACTION = 0.75
REFERENCE_RTOL, REFERENCE_ATOL = 1e-13, 1e-16
MEMORY_T_END = 0.1  # s: short jobs, so that 10 N of them take seconds
TARGETS = {"overhead": 0.10, "scipy": 5.0, "efficiency": 0.90, "writing": 0.05, "odeint": 1.0,
           "ir_per_step": 1500}

# Runs a command and writes the peak RSS (KiB) of that command alone to a file. A process
# forked from this driver would inherit its resident size (numpy, h5py) in ru_maxrss; forked
# from this small launcher it inherits only the launcher's few MiB.
PEAK_RSS_LAUNCHER = """import os, sys
pid = os.fork()
if pid == 0:
    os.execvp(sys.argv[2], sys.argv[2:])
_, status, usage = os.wait4(pid, 0)
with open(sys.argv[1], "w") as f:
    f.write(f"{usage.ru_maxrss} {usage.ru_utime + usage.ru_stime}")
sys.exit(os.waitstatus_to_exitcode(status))
"""


class Run:
    """One finished process: its output, wall time, CPU time (user + system) and peak RSS."""

    def __init__(self, cmd, tmp):
        cmd = [str(c) for c in cmd]
        usage_path = tmp / "usage"
        start = time.perf_counter()
        done = subprocess.run(["/usr/bin/python3", "-I", "-S", "-c", PEAK_RSS_LAUNCHER,
                               usage_path] + cmd, capture_output=True, text=True, cwd=ROOT)
        self.wall = time.perf_counter() - start
        self.stdout, self.stderr = done.stdout, done.stderr
        if done.returncode != 0:
            sys.exit(f"bench: {' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
        rss_kib, cpu = usage_path.read_text().split()
        self.max_rss_mib, self.cpu = int(rss_kib) / 1024, float(cpu)

    def json(self):
        return json.loads(self.stdout)


class Bench:
    """The executables, the study, its resolved jobs and a scratch folder."""

    def __init__(self, args):
        build = Path(args.build_dir).resolve()
        self.oddsweep, self.bare, self.odeint = (build / name for name in (
            "oddsweep", "bench_bare_sundials", "bench_odeint"))
        for exe in (self.oddsweep, self.bare, self.odeint):
            if not exe.exists():
                sys.exit(f"bench: {exe} is missing (configure with -DODDSWEEP_BENCH=ON)")
        self.study = Path(args.study).resolve()
        self.tmp = Path(tempfile.mkdtemp(prefix="oddsweep_bench_", dir="/tmp"))
        self.described = self.describe()
        if len(self.described["axes"]) != 1 or self.described["model"] != "odd_block":
            sys.exit("bench: needs a study of odd_block with one sweep axis")
        self.jobs = len(self.described["jobs"])
        self.parameters = [dict(zip(self.described["parameters"], j["values"]))
                           for j in self.described["jobs"]]
        last = self.jobs - 1
        self.accuracy_jobs = sorted({round(f * last) for f in ACCURACY_FRACTIONS})
        self.callgrind_job = round(CALLGRIND_FRACTION * last)
        self.spread_jobs = sorted(set(range(0, self.jobs, max(1, last // 20))) |
                                  set(self.accuracy_jobs))

    def run(self, cmd):
        return Run(cmd, self.tmp)

    def describe(self, jobs=None):
        cmd = [self.bare, self.study, "--describe"]
        if jobs is not None:
            cmd += ["--jobs", ",".join(map(str, jobs))]
        return self.run(cmd).json()

    def axis_list(self, jobs):
        return "[" + ", ".join(repr(self.described["jobs"][j]["axis_values"][0])
                               for j in jobs) + "]"

    def variant(self, name, sweep=None, t_end=None, record=None, method=None, keep=False):
        """The study with `sweep` as its sweep (None: its own), no threshold search and no
        output (keep: both kept), its whole integrator block written out (t_end and method
        optionally changed), and optionally the series of its first `record` jobs recorded."""
        dropped = ({"record", "threshold", "output", "integrator"}
                   - ({"threshold"} if keep else set()))
        if sweep is not None:
            dropped |= {"sweep", "combine"}
        lines, skipping = [], False
        for line in self.study.read_text().splitlines():
            key = re.match(r"([A-Za-z_][\w-]*)\s*:", line)
            if key:
                skipping = key.group(1) in dropped
            if not skipping:
                lines.append(line)
        integrator = dict(self.described["integrator"], record_dt=self.described["integrator"]
                          ["sample_dt"])
        if t_end is not None:
            integrator["t_end"] = t_end
        if method is not None:
            integrator["method"] = method
        if sweep is not None:
            lines.append(f"sweep:\n  {self.described['axes'][0]}: {sweep}")
        lines.append("integrator: {" + ", ".join(f"{k}: {v!r}" for k, v in integrator.items()) +
                     "}")
        if record:
            lines.append(f"record: {{jobs: {list(range(record))}, series: [z, dz_dt]}}")
        path = self.tmp / f"{name}.yaml"
        path.write_text("\n".join(lines) + "\n")
        return path

    # ---- the measurements --------------------------------------------------------------------
    def oddsweep_run(self, study, threads, name):
        output = self.tmp / f"{name}.h5"
        run = self.run([self.oddsweep, "run", study, "-o", output, "--threads", threads])
        summary = re.search(r"(\d+) jobs in ([\d.]+) s .*solver: (\d+) steps, (\d+) rhs.*"
                            r"journal ([\d.]+) s", run.stderr)
        if not summary:
            sys.exit(f"bench: no summary line in the output of oddsweep run:\n{run.stderr}")
        threshold = re.search(r"threshold search ([\d.]+) s", run.stderr)
        jobs = int(summary.group(1))
        return {"run": run, "output": output, "jobs": jobs, "seconds": float(summary.group(2)),
                "steps": int(summary.group(3)), "rhs_evaluations": int(summary.group(4)),
                "journal": float(summary.group(5)), "cpu_seconds": run.cpu,
                "threshold": float(threshold.group(1)) if threshold else 0.0}

    def cxx(self, exe, threads, jobs=None, final=(), tolerances=None, extra=()):
        cmd = [exe, self.study, "--threads", threads, *extra]
        if jobs:
            cmd += ["--jobs", ",".join(map(str, jobs))]
        if final:
            cmd += ["--final", ",".join(map(str, final))]
        if tolerances:
            cmd += ["--rtol", tolerances[0], "--atol", tolerances[1]]
        return self.run(cmd).json()

    def scipy(self, name, jobs, methods, tolerances=None):
        path = self.tmp / f"{name}.json"
        path.write_text(json.dumps(self.describe(jobs)))
        cmd = ["/usr/bin/python3", ROOT / "bench" / "scipy_odd_block.py", path,
               "--methods", ",".join(methods)]
        if tolerances:
            cmd += ["--rtol", tolerances[0], "--atol", tolerances[1]]
        run = self.run(cmd)
        return [json.loads(line) for line in run.stdout.splitlines()]

    def callgrind(self, name, cmd):
        """The process's total Ir and the inclusive Ir of each of its functions, by name."""
        out = self.tmp / f"callgrind.{name}"
        run = self.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"] + cmd)
        total = int(re.search(r"^totals: (\d+)", out.read_text(), re.M).group(1))
        annotate = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", out],
                                  capture_output=True, text=True, check=True).stdout
        inclusive = {}
        for line in annotate.splitlines():
            m = re.match(r"\s*([\d,]+) \([\s\d.]+%\)\s+\S*?:(.*?) \[", line)
            if m:
                inclusive.setdefault(m.group(2), int(m.group(1).replace(",", "")))
        return run, total, inclusive


def inclusive_ir(inclusive, pattern):
    """The largest inclusive Ir among the functions whose name contains `pattern`."""
    return max((ir for name, ir in inclusive.items() if pattern in name), default=None)


def energy_error(state, reference, parameters):
    """|y - y_ref| / |y_ref| in the energy norm sqrt(|z|^2 + |z'|^2 / omega_0^2)."""
    omega0_sq = parameters["kappa"] / parameters["I"]

    def norm(v):
        return math.sqrt(v[0] ** 2 + v[1] ** 2 + (v[2] ** 2 + v[3] ** 2) / omega0_sq)

    return norm([a - b for a, b in zip(state, reference)]) / norm(reference)


def fmt(value, spec):
    """`value` formatted by `spec`, or a dash as wide."""
    if value is None:
        return "-".rjust(int(re.match(r"\d+", spec).group()))
    return format(value, spec)


def fastest(runs):
    return min(runs, key=lambda r: r["seconds"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-dir", default=str(ROOT / "build"))
    parser.add_argument("--study", default=str(ROOT / "configs" / "hopf_xi.yaml"))
    parser.add_argument("--repeat", type=int, default=None,
                        help="runs of each main sweep, the fastest counts (default 2, quick 1)")
    parser.add_argument("--quick", action="store_true",
                        help="one run per sweep, no error-matched scipy run, N = 1000")
    parser.add_argument("--keep", action="store_true",
                        help="keep the scratch folder (results, callgrind profiles)")
    args = parser.parse_args()
    repeat = args.repeat or (1 if args.quick else 2)
    b = Bench(args)
    acc, cores, load_before = b.accuracy_jobs, os.cpu_count(), os.getloadavg()[0]
    integ = b.described["integrator"]
    study_name = b.study.relative_to(ROOT) if b.study.is_relative_to(ROOT) else b.study
    print(f"oddsweep benchmarks: {study_name}, {b.jobs} jobs of {b.described['model']}; "
          f"{integ['method']} (Dormand-Prince 5(4)), rtol {integ['rtol']:g}, atol "
          f"{integ['atol']:g}, t_end {integ['t_end']:g} s, sample_dt {integ['sample_dt']:g} s")
    print(f"machine: {cores} cores, load average {load_before:.2f} at the start; scratch "
          f"{b.tmp}", flush=True)
    if load_before > 0.5:
        print("  (the machine is busy: timings will be pessimistic, see the end)", flush=True)

    # ---- speed: the whole sweep, 1 and 2 threads, fastest of `repeat` ------------------------
    runs = {}
    # the engine with ARKODE's Dormand-Prince: the baseline of Boost.Odeint's backend, and the
    # engine path that bench_bare_sundials reproduces (the overhead target)
    erk_study = b.variant("arkode_erk", method="arkode_erk", keep=True)
    for threads in (1, 2):
        for k in range(repeat):
            print(f"  sweeps on {threads} thread(s), run {k + 1} of {repeat} ...", flush=True)
            for key, measure in (
                    ("oddsweep", lambda: b.oddsweep_run(b.study, threads, f"sweep_{threads}")),
                    ("oddsweep_erk", lambda: b.oddsweep_run(erk_study, threads,
                                                            f"erk_{threads}")),
                    ("bare", lambda: b.cxx(b.bare, threads, final=acc)),
                    ("odeint", lambda: b.cxx(b.odeint, threads, final=acc))):
                runs.setdefault((key, threads), []).append(measure())
    speed = {key: fastest(r) for key, r in runs.items()}
    print("  fused vector operations; start-up ...", flush=True)
    speed[("fused", 1)] = b.cxx(b.bare, 1, final=acc, extra=["--fused-vector-ops"])
    startup = min((b.run([b.oddsweep, "validate", b.study]) for _ in range(repeat)),
                  key=lambda r: r.wall)

    # ---- accuracy: y(t_end) against a reference -----------------------------------------------
    print("  accuracy: reference and oddsweep's y(t_end) ...", flush=True)
    tight = (REFERENCE_RTOL, REFERENCE_ATOL)
    reference = b.cxx(b.bare, 1, jobs=acc, final=acc, tolerances=tight)["final_states"]
    cross_check = b.cxx(b.odeint, 1, jobs=acc, final=acc, tolerances=tight)["final_states"]

    def recorded_finals(method):
        run = b.oddsweep_run(b.variant(f"accuracy_{method}", b.axis_list(acc), record=len(acc),
                                       method=method), 1, f"accuracy_{method}")
        with h5py.File(run["output"]) as f:
            return {str(job): list(f[f"series/job_{k}/z"][-1]) +
                    list(f[f"series/job_{k}/dz_dt"][-1]) for k, job in enumerate(acc)}

    oddsweep_finals = recorded_finals(integ["method"])
    erk_finals = recorded_finals("arkode_erk")

    def errors(finals):
        return [energy_error(finals[str(j)], reference[str(j)], b.parameters[j]) for j in acc]

    odd_errors = errors(oddsweep_finals)

    def matched_tolerances(final_states):
        """Same tolerances are not the same error: the study's tolerances scaled by a method's
        largest error ratio to the engine's, for a rerun at (about) the engine's accuracy."""
        scale = max(e / o for e, o in zip(errors(final_states), odd_errors))
        return integ["rtol"] / scale, integ["atol"] / scale

    matched = matched_tolerances(speed[("odeint", 1)]["final_states"])
    print(f"  odeint at rtol {matched[0]:.2g} (error-matched) ...", flush=True)
    speed[("matched", 1)] = b.cxx(b.odeint, 1, final=acc, tolerances=matched)

    # ---- scipy ------------------------------------------------------------------------------
    print(f"  scipy: RK45, DOP853, LSODA on jobs {acc} ...", flush=True)
    scipy_acc = b.scipy("accuracy", acc, ("RK45", "DOP853", "LSODA"))
    best = fastest(scipy_acc)
    best_method = best["method"].split("_")[1]
    # the accuracy jobs sit at one end of the sweep: the speed comes from jobs spread over it
    print(f"  scipy: {best_method} (the fastest) on {len(b.spread_jobs)} jobs spread over the "
          f"sweep ...", flush=True)
    best = b.scipy("spread", b.spread_jobs, [best_method])[0]
    scipy_matched = matched_tolerances(best["final_states"])
    best_matched = None
    if not args.quick:
        print(f"  scipy: {best_method} at rtol {scipy_matched[0]:.2g} (error-matched) on the "
              f"same jobs ...", flush=True)
        best_matched = b.scipy("matched", b.spread_jobs, [best_method], scipy_matched)[0]

    # ---- instructions per step: callgrind, one job --------------------------------------------
    print(f"  callgrind: job {b.callgrind_job} ...", flush=True)
    one_job = b.variant("one_job", b.axis_list([b.callgrind_job]))
    cg = {}
    run, total, incl = b.callgrind("oddsweep", [b.oddsweep, "run", one_job, "-o",
                                                b.tmp / "one_job.h5", "--threads", "1"])
    steps = int(re.search(r"solver: (\d+) steps", run.stderr).group(1))
    cg["oddsweep"] = (total, inclusive_ir(incl, "oddsweep::run_job("), steps, incl)
    one_job_erk = b.variant("one_job_erk", b.axis_list([b.callgrind_job]), method="arkode_erk")
    run, total, incl = b.callgrind("oddsweep_erk", [b.oddsweep, "run", one_job_erk, "-o",
                                                    b.tmp / "one_job_erk.h5", "--threads", "1"])
    steps = int(re.search(r"solver: (\d+) steps", run.stderr).group(1))
    cg["oddsweep_erk"] = (total, inclusive_ir(incl, "oddsweep::run_job("), steps, incl)
    for key, cmd in (("bare", [b.bare]), ("fused", [b.bare, "--fused-vector-ops"]),
                     ("odeint", [b.odeint])):
        run, total, incl = b.callgrind(key, cmd + [b.study, "--jobs", b.callgrind_job])
        # the benchmark's timed loop: model, observer and integration of the one job
        cg[key] = (total, inclusive_ir(incl, "run_timed("), run.json()["steps"], incl)

    # ---- memory: N and 10 N short jobs, nothing recorded ----------------------------------------
    n_small = 1000 if args.quick else 2000
    axis = [j["axis_values"][0] for j in b.described["jobs"]]
    memory = {}
    for n in (n_small, 10 * n_small):
        print(f"  memory: {n} jobs of t_end = {MEMORY_T_END:g} s ...", flush=True)
        study = b.variant(f"memory_{n}", f"{{linspace: [{min(axis)!r}, {max(axis)!r}, {n}]}}",
                          t_end=MEMORY_T_END)
        memory[n] = b.oddsweep_run(study, 1, f"memory_{n}")
    load_after = os.getloadavg()[0]

    # ---- the table ------------------------------------------------------------------------
    odd1, odd2 = speed[("oddsweep", 1)], speed[("oddsweep", 2)]
    odd_per_sim = odd1["seconds"] / odd1["jobs"]

    def row(label, key, final_states, two_threads=True):
        one = speed[(key, 1)]
        two = speed.get((key, 2)) if two_threads else None
        total, loop, steps, _ = cg.get(key, (None, None, None, None))
        return {"label": label, "sims1": one["jobs"] / one["seconds"],
                "sims2": two["jobs"] / two["seconds"] if two else None,
                "cpu": 1e3 * one["cpu_seconds"] / one["jobs"],
                "steps": one["steps"] / one["jobs"] if one["steps"] else None,
                "rhs": one["rhs_evaluations"] / one["jobs"],
                "ir_loop": loop / steps if loop else None,
                "ir_total": total / steps if total else None, "errors": errors(final_states)}

    table = [row(f"oddsweep run, {integ['method']} (sweep part)", "oddsweep", oddsweep_finals),
             row("oddsweep run, arkode_erk", "oddsweep_erk", erk_finals),
             row("bare SUNDIALS loop", "bare", speed[("bare", 1)]["final_states"]),
             row("  same, fused N_Vector ops", "fused", speed[("fused", 1)]["final_states"]),
             row("Boost.Odeint dopri5", "odeint", speed[("odeint", 1)]["final_states"]),
             row(f"  same, rtol {matched[0]:.2g} (matched)", "matched",
                 speed[("matched", 1)]["final_states"])]
    for r in scipy_acc:
        if r["method"] == best["method"]:
            r = best
        label = f"scipy {r['method'].split('_')[1]} ({r['jobs']} of {b.jobs} jobs)"
        speed[(r["method"], 1)] = r
        table.append(row(label, r["method"], r["final_states"], two_threads=False))
    if best_matched:
        speed[("scipy_matched", 1)] = best_matched
        table.append(row(f"  same, rtol {scipy_matched[0]:.2g} (matched)", "scipy_matched",
                         best_matched["final_states"], two_threads=False))

    header = (f"{'method':<37}{'sims/s 1T':>10}{'sims/s 2T':>10}{'eff 2T':>7}{'t/t_odd':>8}"
              f"{'CPU ms/sim':>11}{'steps/sim':>10}{'rhs/sim':>9}{'Ir/step':>9}{'(proc)':>8}"
              f"{'max error':>10}")
    print("\n" + header + "\n" + "-" * len(header))
    for r in table:
        eff = r["sims2"] / (2 * r["sims1"]) if r["sims2"] else None
        print(f"{r['label']:<37}{fmt(r['sims1'], '10.2f')}{fmt(r['sims2'], '10.2f')}"
              f"{fmt(eff and 100 * eff, '6.0f')}{'%' if eff else ' '}"
              f"{1 / (odd_per_sim * r['sims1']):8.2f}{fmt(r['cpu'], '11.2f')}"
              f"{fmt(r['steps'], '10.0f')}{fmt(r['rhs'], '9.0f')}{fmt(r['ir_loop'], '9.0f')}"
              f"{fmt(r['ir_total'], '8.0f')}{max(r['errors']):10.1e}")
    print(f"""
  sims/s: simulations per second of wall time, the fastest of {repeat} run(s) ("same, ..."
    rows: one run). oddsweep: the sweep's seconds as `oddsweep run` prints them. scipy:
    1 thread (solve_ivp is serial Python), no online observables, measured on the jobs shown
    (spread over the sweep, or the accuracy jobs) and extrapolated per simulation.
  t/t_odd: wall time per simulation over oddsweep's, 1 thread. CPU ms/sim: user + system,
    1 thread (oddsweep: the whole command). steps, rhs: solver statistics (none from scipy).
  Ir/step: callgrind instructions per accepted step on job {b.callgrind_job} alone: in the job
    (oddsweep::run_job; the benchmark's timed loop: model, observer, integration) and (proc)
    in the whole process (start-up, study parsing and, for oddsweep, journal and HDF5).
  max error: the largest over jobs {acc} of |y(t_end) - y_ref| / |y_ref|
    in the energy norm sqrt(|z|^2 + |z'|^2 / omega_0^2); y_ref: bench_bare_sundials at
    rtol {REFERENCE_RTOL:g}, atol {REFERENCE_ATOL:g}. Per job below.""")

    # ---- checks against the targets -------------------------------------------------------
    bare1 = speed[("bare", 1)]
    erk1 = speed[("oddsweep_erk", 1)]
    overhead = erk1["seconds"] / bare1["seconds"] - 1
    wall = odd1["run"].wall
    ir_overhead = cg["oddsweep_erk"][1] / cg["bare"][1] - 1
    odeint1 = speed[("odeint", 1)]
    vs_odeint = {threads: (speed[("oddsweep", threads)]["jobs"] /
                           speed[("oddsweep", threads)]["seconds"]) /
                 (speed[("odeint", threads)]["jobs"] / speed[("odeint", threads)]["seconds"])
                 for threads in (1, 2)}
    ir_step = cg["oddsweep"][1] / cg["oddsweep"][2]
    ir_step_erk = cg["oddsweep_erk"][1] / cg["oddsweep_erk"][2]
    ir_step_odeint = cg["odeint"][1] / cg["odeint"][2]
    rhs_step = inclusive_ir(cg["oddsweep"][3], "OddBlock::rhs(") / cg["oddsweep"][2]
    scipy_rows = [r for r in table if r["label"].startswith("scipy")]
    scipy_best = max(scipy_rows, key=lambda r: r["sims1"])
    vs_scipy = odd1["jobs"] / odd1["seconds"] / scipy_best["sims1"]
    matched_detail = []
    if best_matched:
        matched_detail.append(f"at (about) oddsweep's error, {best_method} at rtol "
                              f"{scipy_matched[0]:.2g}: "
                              f"{odd1['jobs'] / odd1['seconds'] / table[-1]['sims1']:.1f}x")
    efficiency = odd1["seconds"] / (2 * odd2["seconds"])
    results_file = wall - odd1["seconds"] - odd1["threshold"] - startup.wall
    writing = (odd1["journal"] + results_file) / wall
    small, large = memory[n_small], memory[10 * n_small]
    growth = large["run"].max_rss_mib - small["run"].max_rss_mib

    def target(name, value, goal, ok, *details):
        print(f"  {name + ':':<44}{value:>8}  target {goal:<7} {'ok' if ok else 'MISSED'}")
        for line in details:
            print(f"      {line}")

    print("\nTargets")
    target(f"oddsweep ({integ['method']}) vs Boost.Odeint, 1 thread", f"{vs_odeint[1]:.2f}x",
           f">= {TARGETS['odeint']:.1f}x", vs_odeint[1] >= TARGETS["odeint"],
           f"simulations per second: oddsweep's sweep {odd1['jobs'] / odd1['seconds']:.1f}, "
           f"bench_odeint {odeint1['jobs'] / odeint1['seconds']:.1f}; 2 threads: "
           f"{vs_odeint[2]:.2f}x",
           f"its error {max(errors(oddsweep_finals)):.1e} against odeint's "
           f"{max(errors(odeint1['final_states'])):.1e} (same tolerances, same method)",
           f"before, with arkode_erk: {erk1['jobs'] / erk1['seconds']:.1f} sims/s, "
           f"{(odd1['jobs'] / odd1['seconds']) / (erk1['jobs'] / erk1['seconds']):.2f}x slower "
           f"than now")
    target(f"instructions per step ({integ['method']})", f"{ir_step:.0f}",
           f"<= {TARGETS['ir_per_step']}", ir_step <= TARGETS["ir_per_step"],
           f"in oddsweep::run_job, job {b.callgrind_job}; arkode_erk {ir_step_erk:.0f} "
           f"({ir_step_erk / ir_step:.1f}x), bench_odeint's loop {ir_step_odeint:.0f}",
           f"the right-hand side itself {rhs_step:.0f} per step: the step costs "
           f"{ir_step / rhs_step:.2f}x it (stretch: <= 2x)")
    target("engine overhead (arkode_erk), 1 thread", f"{100 * overhead:+.1f}%",
           f"<= {100 * TARGETS['overhead']:.0f}%", overhead <= TARGETS["overhead"],
           f"oddsweep's sweep {erk1['seconds']:.3f} s / bare SUNDIALS loop "
           f"{bare1['seconds']:.3f} s (wall)",
           f"instructions in one job (callgrind): {100 * ir_overhead:+.2f}%",
           f"the whole command (start-up, journal, threshold, HDF5): {wall:.3f} s wall, "
           f"{100 * (wall / bare1['seconds'] - 1):+.1f}%;",
           f"{odd1['run'].cpu:.3f} s CPU against the loop's {bare1['cpu_seconds']:.3f} s, "
           f"{100 * (odd1['run'].cpu / bare1['cpu_seconds'] - 1):+.1f}%")
    target("oddsweep vs scipy's fastest", f"{vs_scipy:.1f}x", f">= {TARGETS['scipy']:.0f}x",
           vs_scipy >= TARGETS["scipy"],
           f"{scipy_best['label']} at the study's tolerances; its error is "
           f"{max(scipy_best['errors']) / max(odd_errors):.0f}x oddsweep's", *matched_detail)
    target("parallel efficiency at 2 threads", f"{100 * efficiency:.0f}%",
           f">= {100 * TARGETS['efficiency']:.0f}%", efficiency >= TARGETS["efficiency"],
           f"oddsweep's sweep {odd1['seconds']:.3f} s / (2 x {odd2['seconds']:.3f} s)")
    target("writing share of the wall time, 1 thread", f"{100 * writing:.1f}%",
           f"<= {100 * TARGETS['writing']:.0f}%", writing <= TARGETS["writing"],
           f"journal {odd1['journal']:.3f} s + results file {results_file:.3f} s, of "
           f"{wall:.3f} s; the results file: what is left",
           f"after the sweep {odd1['seconds']:.3f} s, the threshold search "
           f"{odd1['threshold']:.3f} s and start-up {startup.wall:.3f} s (`oddsweep validate`)")
    target(f"memory growth, {n_small} -> {10 * n_small} jobs", f"{growth:+.1f} MiB",
           "constant", growth < 1,
           f"peak RSS {small['run'].max_rss_mib:.1f} and {large['run'].max_rss_mib:.1f} MiB, no "
           f"series, t_end {MEMORY_T_END:g} s: {growth * 2**20 / (9 * n_small):.0f} bytes per "
           f"extra job (bench/README.md)",
           f"those sweeps {small['seconds']:.2f} s and {large['seconds']:.2f} s, of which "
           f"journal {small['journal']:.2f} s and {large['journal']:.2f} s "
           f"= {1e6 * large['journal'] / (10 * n_small):.0f} us per job")

    print(f"\nAccuracy: |y(t_end) - y_ref| / |y_ref| per job (job: {b.described['axes'][0]} = " +
          ", ".join(f"{j}: {b.axis_list([j])[1:-1]}" for j in acc) + ")")
    print(f"  {'reference check: Boost.Odeint, rtol 1e-13':<40}" +
          "".join(f"{e:10.1e}" for e in errors(cross_check)))
    for r in table:
        print(f"  {r['label'].strip():<40}" + "".join(f"{e:10.1e}" for e in r["errors"]))
    identical = all(erk_finals[str(j)] == bare1["final_states"][str(j)] for j in acc)
    print(f"  oddsweep's y(t_end) with arkode_erk (its recorded series) and the bare loop's are "
          f"{'bit-identical' if identical else 'NOT bit-identical'}")
    identical = all(oddsweep_finals[str(j)] == odeint1["final_states"][str(j)] for j in acc)
    print(f"  oddsweep's y(t_end) with {integ['method']} and bench_odeint's are "
          f"{'bit-identical' if identical else 'NOT bit-identical'}")

    print(f"\nWhere the instructions go, job {b.callgrind_job} (callgrind, inclusive Ir per step)")
    for key, names in (("oddsweep", ("oddsweep::run_job(", "oddsweep::Integrator::run(",
                                     "Dopri5<std::array<double, 4ul> >::advance(",
                                     "OddBlock::rhs(", "OddBlockObserver::sample(",
                                     "ParameterResolver::resolve(",
                                     "ResultWriter::ResultWriter(", "JournalWriter::append(",
                                     "parse_study(", "_dl_start")),
                       ("oddsweep_erk", ("oddsweep::run_job(", "oddsweep::Integrator::run(",
                                         "ERKStepEvolve", "N_VLinearCombination",
                                         "Integrator::Impl::rhs(", "OddBlock::rhs(",
                                         "OddBlockObserver::sample(",
                                         "ParameterResolver::resolve(",
                                         "ResultWriter::ResultWriter(", "JournalWriter::append(",
                                         "parse_study(", "_dl_start")),
                       ("bare", ("run_timed(", "BareErkLoop::run(", "ERKStepEvolve",
                                 "N_VLinearCombination", "BareErkLoop::rhs(", "OddBlock::rhs(",
                                 "OddBlockObserver::sample(")),
                       ("fused", ("run_timed(", "ERKStepEvolve", "N_VLinearCombination")),
                       ("odeint", ("run_timed(", "OdeintLoop::run(", "OddBlock::rhs(",
                                   "OddBlockObserver::sample("))):
        total, _, steps, incl = cg[key]
        per_step = {n.rstrip("("): inclusive_ir(incl, n) / steps for n in names
                    if inclusive_ir(incl, n) is not None}
        parts = [f"{n} {v:.0f}" if v >= 10 else f"{n} {v:.2f}" for n, v in per_step.items()]
        print(textwrap.fill(f"{key} ({steps} steps, {total:,} Ir): " + ", ".join(parts),
                            width=100, initial_indent="  ", subsequent_indent="      "))

    print(f"\nload average {load_before:.2f} at the start, {load_after:.2f} at the end, on "
          f"{cores} cores")
    if max(load_before, load_after) > 0.5:
        print(textwrap.fill(
            "WARNING: other processes were running (other people's builds?): wall-clock rates, "
            "and most of all the 2-thread efficiency, are pessimistic; Ir/step is not affected. "
            "Rerun on a quiet machine to judge the timing targets.", width=100,
            initial_indent="  ", subsequent_indent="  "))
    if args.keep:
        print(f"  kept {b.tmp} (callgrind_annotate {b.tmp}/callgrind.<method>)")
    else:
        shutil.rmtree(b.tmp)


if __name__ == "__main__":
    main()
