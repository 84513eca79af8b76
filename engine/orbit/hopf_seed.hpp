// Seeds of a cycle from its rest state's Hopf mode.
//
// Near a Hopf point the cycle is, to leading order, the critical mode's ellipse
//
//     x(t) = x* + 2 r Re(q e^{i omega t}),   T = 2 pi / omega,   |q| = 1,
//
// x* the rest state, sigma + i omega the leading eigenvalue of the Jacobian there, q its
// eigenvector (hopf_cycle_seed: the seed's state at t = 0 and its whole curve, for multiple
// shooting). The radius is the first Lyapunov coefficient's amplitude law (hopf.hpp, the normal
// form z' = (sigma + i omega) z + c1 z |z|^2): r^2 = -sigma / Re(c1). A branch from the
// threshold's Hopf point p* writes it r^2 = radius_squared_slope (p - p*) (search.hpp: sigma =
// crossing_speed (p - p*) to first order; branch.hpp); a job has its own linearisation, so
// sigma, omega, q and c1 at its own parameters give its seed without a threshold (job_seed). A
// cycle exists there where -sigma / Re(c1) > 0: past a supercritical Hopf point (stable), or
// before a subcritical one (unstable). c1 is evaluated at the job's rest state, not at p*: the
// law's error is then O(sigma) relative, which Newton removes.
//
// Where the cubic normal form decides nothing (degenerate: Re(c1) = 0 within its error, as for a
// rhs linear near x* up to a saturation, whose cycle is born at a finite amplitude), the radius
// is where the mode neither grows nor decays over T: with the adjoint eigenvector p (p^H q = 1,
// so that the seed at r has modal amplitude p^H (x - x*) = r), the growth
// g(r) = log(|p^H (phi_T(x* + 2 r Re q) - x*)| / r) over r = s 2^k, k = -30 .. 30,
// s = 1 + max |x*|, and at its first change of sign from the smallest r (the cycle nearest to
// rest) the zero by bisection in log r to a relative 1e-3 (Newton does the rest): one shot of
// a period per value. No change of sign (the mode decays or grows at every amplitude, or the
// shots fail beyond some r): no seed, and why.
#pragma once

#include "flow.hpp"
#include "orbit.hpp"

#include <Eigen/Core>

#include <string>

namespace oddsweep {

/// The ellipse x* + 2 r Re(q e^{i omega t}) as a seed: its state at t = 0, period 2 pi / omega,
/// the curve, `shifts` zeros, source "hopf".
OrbitSeed hopf_cycle_seed(const Eigen::VectorXd& rest, const Eigen::VectorXcd& q, double frequency,
                          double r, std::size_t shifts);

/// The seed of `model`'s cycle from its own linearisation (the header). Empty state and the
/// reason in `why` where there is none: no linearisation or rest state, a real leading mode,
/// no normal form, a radius law of the wrong sign, no zero of a degenerate mode's growth.
OrbitSeed job_hopf_seed(const Model& model, const FlowSettings& flow, std::size_t shifts,
                        std::string& why);

}  // namespace oddsweep
