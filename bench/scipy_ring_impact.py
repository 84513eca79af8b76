"""One impact of the 12-ring projectile: oddsweep against scipy's solve_ivp (BDF).

The model on the scipy side is **this benchmark's own copy** of the lattice equations of
`ring_impact` (studies/lattice.hpp, contact.hpp, ring_impact.cpp), in numpy, with the same
analytic Jacobian:

    m r_v'' = sum of bond, hinge (with odd motors) and wall forces on vertex v, no gravity;
    bond (i, j):   F_i = [k (|d| - a) + c_b (v_j - v_i).e] e = -F_j,  d = r_j - r_i, e = d/|d|;
    hinge (i, j, l), theta = atan2(u x w, u.w), u = r_l - r_j, w = r_i - r_j:
                   tau = -kappa dtheta - Gamma dtheta' + clip(kappa_a (dtheta_{j-1} -
                   dtheta_{j+1}), +-tau_max),  F_p = tau d theta / d r_p;
    wall y = 0:    delta = r_v - y, F_y = k_c f(delta) + c_c f'(delta) delta',
                   F_x = -mu k_c f(delta) tanh(v_x / v_s), f the C1 ramp over eps.

Both sides integrate the same launch (ring of 12, vertex 9 lowest, launch_gap above the wall,
all vertices at (0, -v0)) from 0 to t_end at the same rtol and atol, with the same two event
functions (touch and release: the smallest vertex gap through 0) and output at the same
sample times (scipy: t_eval). oddsweep also runs its online observer (S1, S2, the window,
the self-intersection check) at every sample, which scipy does not: scipy is flattered a
little. The outgoing momentum of both is printed as the check that they solve the same
problem.

    /usr/bin/python3 bench/scipy_ring_impact.py --build-dir build [--repeat 3]

prints the times, the ratio scipy / oddsweep and the momenta (one JSON object with --json).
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
import time

import numpy as np
from scipy.integrate import solve_ivp

ROOT = pathlib.Path(__file__).resolve().parents[1]

# Every parameter fixed in the study below, so both sides use the same values.
PARAMETERS = {
    "N": 12, "a": 0.075, "vertex_mass": 0.2, "kappa": 20e-3, "Gamma": 4e-3, "kappa_a": 9.9e-3,
    "tau_max": 12e-3, "v0": 0.26, "launch_gap": 1e-3, "bond_stiffness": 1e5,
    "bond_damping": 200.0, "contact_stiffness": 5e3, "contact_damping": 10.0, "friction": 0.5,
    "contact_smoothing": 1e-4, "slip_velocity": 5e-3,
}
VERTEX_RADIUS = 0.025
RTOL, ATOL, T_END, SAMPLE_DT = 1e-9, 1e-11, 3.0, 0.005


def polar_hessian(w):
    """d(z x w / |w|^2)/dw for each row of w (n x 2): n x 2 x 2."""
    wx, wy = w[:, 0], w[:, 1]
    s2 = (wx * wx + wy * wy) ** 2
    h = np.empty((len(w), 2, 2))
    h[:, 0, 0] = 2 * wx * wy / s2
    h[:, 0, 1] = h[:, 1, 0] = (wy * wy - wx * wx) / s2
    h[:, 1, 1] = -h[:, 0, 0]
    return h


class Ring:
    """The benchmark's copy of ring_impact's equations (module docstring)."""

    def __init__(self, p):
        self.n = n = int(p["N"])
        self.p = p
        self.P = 2 * n
        radius = p["a"] / (2 * math.sin(math.pi / n))
        angle = 2 * math.pi * np.arange(n) / n
        self.rest_positions = np.stack(
            [radius * np.cos(angle),
             radius * np.sin(angle) + radius + VERTEX_RADIUS + p["launch_gap"]], axis=1)
        self.rest_angle = (n - 2) * math.pi / n
        j = np.arange(n)
        self.prev, self.next = (j - 1) % n, (j + 1) % n
        # Coordinates of hinge h's vertices (i, j, l) in q: 6 indices per hinge.
        self.hinge_dofs = np.stack([2 * self.prev, 2 * self.prev + 1, 2 * j, 2 * j + 1,
                                    2 * self.next, 2 * self.next + 1], axis=1)
        self.bond_dofs = np.stack([2 * j, 2 * j + 1, 2 * self.next, 2 * self.next + 1], axis=1)

    def initial_state(self):
        y = np.zeros(2 * self.P)
        y[:self.P] = self.rest_positions.ravel()
        y[self.P + 1::2] = -self.p["v0"]
        return y

    def gaps(self, y):
        return y[1:self.P:2] - VERTEX_RADIUS

    def _hinges(self, r, v):
        """Deviations, rates, gradients (n x 6) and the arms of every hinge."""
        u = r[self.next] - r
        w = r[self.prev] - r
        theta = np.arctan2(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0], np.sum(u * w, axis=1))
        deviation = np.remainder(theta - self.rest_angle + math.pi, 2 * math.pi) - math.pi
        gi = np.stack([-w[:, 1], w[:, 0]], axis=1) / np.sum(w * w, axis=1)[:, None]
        gl = np.stack([u[:, 1], -u[:, 0]], axis=1) / np.sum(u * u, axis=1)[:, None]
        grad = np.concatenate([gi, -(gi + gl), gl], axis=1)
        velocity = np.concatenate([v[self.prev], v, v[self.next]], axis=1)
        rate = np.sum(grad * velocity, axis=1)
        return deviation, rate, grad, velocity, u, w

    def _motor(self, deviation):
        p = self.p
        drive = p["kappa_a"] * (deviation[self.prev] - deviation[self.next])
        linear = np.abs(drive) <= p["tau_max"]
        return np.where(linear, drive, np.copysign(p["tau_max"], drive)), linear

    def _wall(self, y):
        """Penetration, ramp f, f', f'' and the friction factor per vertex."""
        eps = self.p["contact_smoothing"]
        delta = -self.gaps(y)
        deep = delta >= eps
        inside = (delta > 0) & ~deep
        f = np.where(deep, delta - 0.5 * eps, np.where(inside, 0.5 * delta * delta / eps, 0.0))
        df = np.where(deep, 1.0, np.where(inside, delta / eps, 0.0))
        ddf = np.where(inside, 1.0 / eps, 0.0)
        return f, df, ddf

    def rhs(self, _t, y):
        p, P = self.p, self.P
        r = y[:P].reshape(-1, 2)
        v = y[P:].reshape(-1, 2)
        force = np.zeros((self.n, 2))
        d = r[self.next] - r
        dv = v[self.next] - v
        length = np.linalg.norm(d, axis=1)
        e = d / length[:, None]
        tension = p["bond_stiffness"] * (length - p["a"]) + p["bond_damping"] * np.sum(dv * e, 1)
        force += tension[:, None] * e
        force[self.next] -= tension[:, None] * e
        deviation, rate, grad, _, _, _ = self._hinges(r, v)
        tau_a, _ = self._motor(deviation)
        tau = -p["kappa"] * deviation - p["Gamma"] * rate + tau_a
        hinge_force = tau[:, None] * grad
        force[self.prev] += hinge_force[:, 0:2]
        force += hinge_force[:, 2:4]
        force[self.next] += hinge_force[:, 4:6]
        f, df, _ = self._wall(y)
        rate_in = -v[:, 1]
        load = p["contact_stiffness"] * f
        force[:, 1] += load + p["contact_damping"] * df * rate_in
        force[:, 0] -= p["friction"] * load * np.tanh(v[:, 0] / p["slip_velocity"])
        return np.concatenate([y[P:], force.ravel() / p["vertex_mass"]])

    def jacobian(self, _t, y):
        p, P, n = self.p, self.P, self.n
        r = y[:P].reshape(-1, 2)
        v = y[P:].reshape(-1, 2)
        dfdq = np.zeros((P, P))
        dfdv = np.zeros((P, P))
        # Bonds.
        d = r[self.next] - r
        dv = v[self.next] - v
        length = np.linalg.norm(d, axis=1)
        e = d / length[:, None]
        ee = e[:, :, None] * e[:, None, :]
        across = np.eye(2)[None] - ee
        k, cb = p["bond_stiffness"], p["bond_damping"]
        stiff = (k * (ee + (1 - p["a"] / length)[:, None, None] * across)
                 + cb * np.einsum("bij,bjk->bik",
                                  e[:, :, None] * dv[:, None, :]
                                  + np.sum(dv * e, 1)[:, None, None] * np.eye(2)[None],
                                  across) / length[:, None, None])
        damp = cb * ee
        bond_q = np.block([[-stiff, stiff], [stiff, -stiff]])
        bond_v = np.block([[-damp, damp], [damp, -damp]])
        rows = self.bond_dofs[:, :, None]
        cols = self.bond_dofs[:, None, :]
        np.add.at(dfdq, (rows, cols), bond_q)
        np.add.at(dfdv, (rows, cols), bond_v)
        # Hinges.
        deviation, rate, grad, velocity, u, w = self._hinges(r, v)
        tau_a, linear = self._motor(deviation)
        tau = -p["kappa"] * deviation - p["Gamma"] * rate + tau_a
        A, B = polar_hessian(w), -polar_hessian(u)
        hess = np.zeros((n, 6, 6))
        hess[:, 0:2, 0:2] = A
        hess[:, 0:2, 2:4] = -A
        hess[:, 2:4, 0:2] = -A
        hess[:, 2:4, 2:4] = A + B
        hess[:, 2:4, 4:6] = -B
        hess[:, 4:6, 2:4] = -B
        hess[:, 4:6, 4:6] = B
        dtau = -p["kappa"] * grad - p["Gamma"] * np.einsum("hij,hj->hi", hess, velocity)
        own_q = grad[:, :, None] * dtau[:, None, :] + tau[:, None, None] * hess
        own_v = -p["Gamma"] * grad[:, :, None] * grad[:, None, :]
        rows = self.hinge_dofs[:, :, None]
        np.add.at(dfdq, (rows, self.hinge_dofs[:, None, :]), own_q)
        np.add.at(dfdv, (rows, self.hinge_dofs[:, None, :]), own_v)
        coupling = p["kappa_a"] * linear[:, None, None] * grad[:, :, None]
        np.add.at(dfdq, (rows, self.hinge_dofs[self.prev][:, None, :]),
                  coupling * grad[self.prev][:, None, :])
        np.add.at(dfdq, (rows, self.hinge_dofs[self.next][:, None, :]),
                  -coupling * grad[self.next][:, None, :])
        # Wall.
        f, df, ddf = self._wall(y)
        rate_in = -v[:, 1]
        slide = np.tanh(v[:, 0] / p["slip_velocity"])
        kc, cc, mu = p["contact_stiffness"], p["contact_damping"], p["friction"]
        ys = 2 * np.arange(n) + 1
        xs = ys - 1
        dfdq[ys, ys] += -(kc * df + cc * ddf * rate_in)
        dfdv[ys, ys] += -cc * df
        dfdq[xs, ys] += mu * kc * df * slide
        dfdv[xs, xs] += -mu * kc * f * (1 - slide * slide) / p["slip_velocity"]
        jac = np.zeros((2 * P, 2 * P))
        jac[:P, P:] = np.eye(P)
        jac[P:, :P] = dfdq / p["vertex_mass"]
        jac[P:, P:] = dfdv / p["vertex_mass"]
        return jac


def run_scipy(repeat):
    ring = Ring(PARAMETERS)
    touch = lambda t, y: ring.gaps(y).min()  # noqa: E731
    release = lambda t, y: ring.gaps(y).min()  # noqa: E731
    touch.direction, release.direction = -1, 1
    times = np.append(np.arange(0, T_END, SAMPLE_DT), T_END)
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        solution = solve_ivp(ring.rhs, (0, T_END), ring.initial_state(), method="BDF",
                             t_eval=times, rtol=RTOL, atol=ATOL, jac=ring.jacobian,
                             events=[touch, release])
        best = min(best, time.perf_counter() - start)
    if not solution.success:
        sys.exit(f"solve_ivp failed: {solution.message}")
    release_times = solution.t_events[1]
    y_release = solution.y_events[1][-1]
    momentum = PARAMETERS["vertex_mass"] * y_release[ring.P:].reshape(-1, 2).sum(axis=0)
    return {"seconds": best, "steps": None, "rhs_evaluations": int(solution.nfev),
            "jacobians": int(solution.njev), "lu": int(solution.nlu),
            "release_time": float(release_times[-1]), "px_out": float(momentum[0]),
            "py_out": float(momentum[1])}


def run_oddsweep(build_dir, repeat):
    lines = ["study: bench_ring_impact", "model: ring_impact", "parameters:"]
    lines += [f"  {name}: {value!r}" for name, value in PARAMETERS.items()]
    lines += ["integrator:", "  method: cvode_bdf", f"  rtol: {RTOL!r}", f"  atol: {ATOL!r}",
              f"  t_end: {T_END!r}", f"  sample_dt: {SAMPLE_DT!r}"]
    binary = pathlib.Path(build_dir) / "oddsweep"
    best, counters = math.inf, ""
    with tempfile.TemporaryDirectory() as tmp:
        study = pathlib.Path(tmp) / "bench_ring_impact.yaml"
        study.write_text("\n".join(lines) + "\n")
        output = pathlib.Path(tmp) / "out.h5"
        for _ in range(repeat):
            output.unlink(missing_ok=True)
            done = subprocess.run([str(binary), "run", str(study), "-o", str(output),
                                   "--threads", "1"], capture_output=True, text=True,
                                  check=True)
            match = re.search(r"1 jobs in ([0-9.]+) s.*solver: (\d+) steps, (\d+) rhs, "
                              r"(\d+) Jacobians", done.stderr)
            if not match:
                sys.exit(f"unexpected output of oddsweep run:\n{done.stderr}")
            best = min(best, float(match.group(1)))
            counters = match.groups()[1:]
        import h5py  # the Debian package; only needed here
        with h5py.File(output, "r") as f:
            values = {name: float(f[name][0]) for name in ("px_out", "py_out", "release_time")}
    return {"seconds": best, "steps": int(counters[0]), "rhs_evaluations": int(counters[1]),
            "jacobians": int(counters[2]), **values}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-dir", default=str(ROOT / "build"))
    parser.add_argument("--repeat", type=int, default=3, help="runs of each; the fastest counts")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    engine = run_oddsweep(args.build_dir, args.repeat)
    scipy = run_scipy(args.repeat)
    ratio = scipy["seconds"] / engine["seconds"]
    if args.json:
        print(json.dumps({"oddsweep": engine, "scipy_bdf": scipy, "ratio": ratio}))
        return
    print(f"one 12-ring impact, t_end = {T_END} s, rtol = {RTOL:g}, atol = {ATOL:g}, "
          f"analytic Jacobian on both sides (fastest of {args.repeat})")
    for name, run in (("oddsweep (CVODE BDF, KLU)", engine),
                      ("scipy solve_ivp BDF (numpy copy)", scipy)):
        print(f"  {name:34s} {run['seconds']:8.3f} s   rhs {run['rhs_evaluations']:6d}   "
              f"Jacobians {run['jacobians']:5d}   release {run['release_time']:.6f} s   "
              f"p_out = ({run['px_out']:+.8f}, {run['py_out']:+.8f}) kg m/s")
    print(f"  ratio scipy / oddsweep: {ratio:.1f}")


if __name__ == "__main__":
    main()
