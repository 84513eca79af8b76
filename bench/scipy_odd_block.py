"""The odd block's sweep with scipy.integrate.solve_ivp, for scripts/bench.

The right-hand side below is this benchmark's own copy of the odd block (docs/physics/odd-block.md;
the model itself is studies/odd_block.cpp), written for speed in Python:

    I z'' = -kappa z + f(z) - Gamma z',   z = dtheta1 + i dtheta2,
    f(z)  = i kappa_a z                      if |kappa_a z| < tau_max
          = i tau_max sgn(kappa_a) z / |z|   otherwise (motor saturation),

with y = (dtheta1, dtheta2, dtheta1', dtheta2'), y(0) = (z0 cos a, z0 sin a, v0 cos b,
v0 sin b) for a = z0_angle, b = v0_angle. For a state of 4 components, scalar float
arithmetic returning a numpy array is several times faster than array expressions (each
numpy operation costs a microsecond of call overhead), so that is the form used: the fairest
scipy can be made without leaving Python.

The jobs (their resolved parameters, tolerances, t_end and sample step) are not re-derived
here: they come from `bench_bare_sundials STUDY --describe --jobs ...`, i.e. from the engine's
own parser and expression evaluator. solve_ivp reports the state at every sample time
(t_eval, the engine's grid); it does not run the model's online observables, which the C++
loops do, so this side is flattered slightly.

    /usr/bin/python3 bench/scipy_odd_block.py JOBS.json --methods RK45,DOP853,LSODA

prints one JSON object per method (the fields of bench/README.md).
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp


def odd_block_rhs(p):
    """The right-hand side f(t, y) of one odd block, parameters p by name."""
    kappa, tau_max, inertia, gamma, kappa_a = (p["kappa"], p["tau_max"], p["I"], p["Gamma"],
                                               p["kappa_a"])
    saturated_torque = math.copysign(tau_max, kappa_a)

    def rhs(_t, y):
        x1, x2, v1, v2 = y
        r = math.hypot(x1, x2)
        if abs(kappa_a) * r < tau_max:
            f1, f2 = -kappa_a * x2, kappa_a * x1
        else:
            f1, f2 = -saturated_torque * x2 / r, saturated_torque * x1 / r
        return np.array([v1, v2, (-kappa * x1 + f1 - gamma * v1) / inertia,
                         (-kappa * x2 + f2 - gamma * v2) / inertia])

    return rhs


def initial_state(p):
    return [p["z0"] * math.cos(p["z0_angle"]), p["z0"] * math.sin(p["z0_angle"]),
            p["v0"] * math.cos(p["v0_angle"]), p["v0"] * math.sin(p["v0_angle"])]


def sample_times(integrator):
    """The engine's grid: k sample_dt (multiplied, never accumulated) below t_end, then t_end."""
    dt, t_end = integrator["sample_dt"], integrator["t_end"]
    times = []
    k = 0
    while k * dt < t_end:
        times.append(k * dt)
        k += 1
    times.append(t_end)
    return np.array(times)


def run_method(method, described, rtol, atol):
    integrator = described["integrator"]
    times = sample_times(integrator)
    names = described["parameters"]
    report = {"method": "scipy_" + method, "threads": 1, "jobs": len(described["jobs"]),
              "failed": 0, "steps": None, "rhs_evaluations": 0, "final_states": {}}
    wall, cpu = time.perf_counter(), time.process_time()
    for job in described["jobs"]:
        p = dict(zip(names, job["values"]))
        solution = solve_ivp(odd_block_rhs(p), (0.0, integrator["t_end"]), initial_state(p),
                             method=method, t_eval=times, rtol=rtol, atol=atol)
        report["failed"] += solution.status != 0
        report["rhs_evaluations"] += int(solution.nfev)
        report["final_states"][str(job["index"])] = [float(v) for v in solution.y[:, -1]]
    report["seconds"] = time.perf_counter() - wall
    report["cpu_seconds"] = time.process_time() - cpu
    return report


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("jobs", help="JSON from `bench_bare_sundials STUDY --describe`")
    parser.add_argument("--methods", default="RK45,DOP853,LSODA")
    parser.add_argument("--rtol", type=float, help="default: the study's")
    parser.add_argument("--atol", type=float, help="default: the study's")
    args = parser.parse_args()
    with open(args.jobs) as f:
        described = json.load(f)
    if described["model"] != "odd_block":
        sys.exit(f"scipy_odd_block.py: the study's model is {described['model']}, not odd_block")
    rtol = args.rtol or described["integrator"]["rtol"]
    atol = args.atol or described["integrator"]["atol"]
    for method in args.methods.split(","):
        print(json.dumps(run_method(method, described, rtol, atol)), flush=True)


if __name__ == "__main__":
    main()
