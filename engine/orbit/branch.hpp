// Branches of cycles: pseudo-arclength continuation in one parameter p, from a Hopf point.
//
// A branch point is Z = (x0, T, s, p) with the shooting system F(Z) = 0 of orbit.hpp (its
// phase conditions referred to the previous point); with `segments` m > 1 (OrbitSettings) it is
// Z = (x_0, ..., x_{m-1}, T, s, p) with multiple_shooting.hpp's system, for cycles one shot
// cannot hold (a long period, a multiplier of 1e13: that header). From the two last points
// Z_{k-1}, Z_k the secant tau = (Z_k - Z_{k-1}) / |Z_k - Z_{k-1}| predicts Z_k + h tau (every
// segment's start moved along it), and Newton corrects on
//
//     F(Z) = 0,   <tau, Z - Z_k> = h          (the arclength condition),
//
// in the norm |dZ|^2 = dp^2 + w^2 |dx_0|^2, w = |p_2 - p_1| / |x_0,2 - x_0,1| from the first
// two points, so that state and parameter weigh alike at the start whatever their units. T,
// the shifts and the other segments' starts are left out: they follow from x_0 and p (T and s
// by the closing, x_i = phi_{i T/m}(x_0) by continuity), so they add no direction of their own
// to the branch, and counting the x_i would weigh the state m times over and make w, the
// steps and the located bifurcations depend on the number of segments. The condition is then
// the same whatever m, and with m = 1 single shooting's. Because the parameter is an unknown,
// the corrector goes round a fold of cycles, where p turns back and a nontrivial multiplier
// passes +1.
//
// The corrector's cost. A shot with the monodromy integrates the n - q sensitivities with the
// state, in the error test: for the hexagon (24 of them) about 50 times a plain shot's CPU
// (bench/orbit_cost.py). So the corrector is Broyden's method on the matrix
// [dF/dz dF/dp] of the previous point: its closing rows (Dg Phi - I, ...; with segments all
// the segments' continuity and closure rows, updated as dense rows) start from that point's,
// each plain shot updates them along its step, the first along the predictor's step from that
// point (rank one, while the residual at either end is above the tolerance: below it the
// differences are the integration's noise), and the condition rows (phase, invariants) are
// formed exactly at each iterate. Only a step that leaves more
// than 0.9 of the residual forms the matrix again at the iterate. The converged point then
// gets one shot with the monodromy (its Floquet multipliers, and the next corrector's matrix;
// with segments, each segment's matrix: the monodromy is their product and the multipliers
// the eigenvalues of their cyclic block matrix, multiple_shooting.hpp) and one for dF/dp, a
// forward difference of the residual (the model rebuilt at p + h). It has converged when
// max |r| <= tolerance (1 + max |x_i|), over every segment's rows, its last step was within
// sqrt(tolerance) of that and the arclength condition holds to sqrt(tolerance) h (the point
// may sit anywhere along the branch; on it, F is what counts). The first step is the chord
// between the two start cycles; a corrector that converges within 6 iterations doubles the
// next step, up to `step`; one that fails halves it (6 times at most, then the branch ends).
//
// Landing on a grid (`grid` > 0, as AUTO-07p's user-defined points): where the next value
// p_g = lower + k grid along the secant is at most two steps h away (the step the control
// doubles to after a quick corrector), the step goes to it and the corrector holds p = p_g
// (the arclength row replaced by dp = 0), so that the branch has a point at every grid value
// it passes and its values there need no interpolation; a point landed on a bound ends the
// branch. Where that corrector fails (at a fold dF/dz is singular) the arclength step is taken
// instead.
//
// Multipliers at none (`multipliers` false): no shot with the monodromy at converged points.
// Broyden's matrix goes on from point to point (formed again only where a step stalls), the
// multipliers stay empty (stored NaN), the stability not computed, and neither period
// doubling nor torus is looked for; folds still are (p turning back needs no multipliers).
// For a branch whose content is its observables (an amplitude curve) this leaves the plain
// shots alone, where one with the monodromy costs tens of them (bench/orbit_cost.py). Near a
// Hopf point, where a multiplier is close to 1, the secant matrix is poor along its mode and
// steps stall: there the matrix is formed again, as with multipliers, but with the
// sensitivities out of the error test (flow.hpp): it only steers Newton, whose converged point
// is set by the plain shots' residual alone.
//
// Start: from a converged orbit at p0 (continue_branch_from), then the one at p0 + dp from
// it; or at the Hopf point p* with critical eigenvalue i omega and eigenvector q (|q| = 1),
// the first Lyapunov coefficient's amplitude law r^2 = radius_squared_slope (p - p*) gives
// the first two cycles x = x* + 2 r Re(q), T = 2 pi / omega at r = start_amplitude and 2 r,
// each converged at its fixed p (converge_orbit, whose last Newton step with the matrix gives
// the start's multipliers to 1e-8; with segments converge_orbit_segments, whose converged
// segments' starts the corrector goes on from; with `multipliers` false by the corrector with
// p held, the segments started on the seed's ellipse, the matrix formed once, at the first
// seed, the second from the first's by Broyden's updates and referred to it, a start on the
// rest state failing), before the secant steps. Every cycle of the
// branch keeps the rest state's level of each conserved quantity (BranchModel::invariants), as a
// cycle born at the Hopf point does (a seed x* + 2 r Re(q) may carry some: the wheel would spin).
//
// Bifurcations along the branch, between consecutive points, by the sign changes of test
// functions of the nontrivial multipliers:
//   fold            p turns back (d p/d s changes sign); located by parabolic refinement of
//                   p over the arclength (each new point corrected on the branch) until
//                   successive estimates agree to `fold_tolerance`;
//   period_doubling a real multiplier passes -1: prod (mu + 1) over the real ones changes sign;
//   torus           a complex pair passes the unit circle: prod (|mu|^2 - 1) over the pairs
//                   changes sign and so does the number of complex multipliers outside the
//                   circle (two real multipliers that meet inside it and leave as a pair
//                   change the sign alone: no bifurcation);
// the last two located by the Illinois method (regula falsi, an end kept twice halving its
// value) on the arclength along the chord of the two points around the sign change, each
// iterate corrected on the branch with its multipliers, until successive estimates of p agree
// to `fold_tolerance`; where a corrector fails, the estimate interpolated linearly in p
// between the two points (located false).
#pragma once

#include "orbit.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace oddsweep {

struct BranchSettings {
  double lower = 0, upper = 0;  ///< the branch ends where p leaves [lower, upper]
  double step = 0;              ///< the largest arclength step, units of p
  int max_points = 200;
  double fold_tolerance = 1e-9;  ///< of a fold's, period doubling's or torus' p, units of p
  int trivial = 1;               ///< trivial multipliers per cycle
  /// > 0: a point at every p = lower + k grid the branch passes (the header's landing)
  double grid = 0;
  /// false: no monodromy at the branch points (the header's "Multipliers at none")
  bool multipliers = true;
  /// Called after each point the secant steps take (the branch's points so far, the last p),
  /// on the thread that follows the branch; none: nothing is told.
  std::function<void(std::size_t points, double p)> on_point;
};

/// The model at a value of the parameter, and its symmetries (acting through that instance).
struct BranchModel {
  std::unique_ptr<Model> model;
  std::vector<OrbitSymmetry> symmetries;
  std::vector<OrbitInvariant> invariants;
  DiscreteSymmetry discrete;  ///< the discrete part of the closing (power 0: none)
};
using BranchModelAt = std::function<BranchModel(double p)>;

struct BranchPoint {
  double parameter = kNaN;
  Orbit orbit;  ///< converged, with its multipliers and stability
};

struct BranchBifurcation {
  std::string kind;  ///< "fold", "period_doubling", "torus"
  /// Located to fold_tolerance (its refinement converged); else the estimate of the points
  /// around it (interpolated, or the turning point itself).
  bool located = false;
  double parameter = kNaN;
  double period = kNaN;
  std::size_t after = 0;  ///< index of the branch point before it (a fold not located: the
                          ///< turning point's)
};

struct Branch {
  bool started = false;          ///< the Hopf point's first cycles converged
  std::string end;               ///< why the branch ends ("left [lower, upper]", ...)
  double hopf_parameter = kNaN;  ///< p*
  std::vector<BranchPoint> points;
  std::vector<BranchBifurcation> bifurcations;
};

/// What the continuation needs of the Hopf point (search.hpp's ThresholdPoint and the leading
/// mode of the linearisation at p*).
struct HopfStart {
  double parameter = kNaN;             ///< p*
  double frequency = kNaN;             ///< omega, rad/s
  double radius_squared_slope = kNaN;  ///< d r^2 / dp (its sign: the side of the cycles)
  Eigen::VectorXd rest;                ///< x* (the model's full state)
  Eigen::VectorXcd eigenvector;        ///< q, unit norm
};

/// Follows the branch from the Hopf point. Never throws for a failed point: the branch ends
/// there and `end` says why. A stop request (stop.hpp: SIGTERM, SIGINT) is polled at every
/// corrector iteration and throws Interrupted.
Branch continue_branch(const BranchModelAt& model_at, const HopfStart& hopf, double start_amplitude,
                       const OrbitSettings& settings, const BranchSettings& branch);

/// Follows the branch through a converged orbit instead (a relative periodic orbit of a model
/// with no rest state to bifurcate from: a rolling wheel): the cycle from `seed` at p = start,
/// then from it the cycle at start + start_step, then the secant steps as above (hopf_parameter
/// NaN). Never throws for a failed point.
Branch continue_branch_from(const BranchModelAt& model_at, const OrbitSeed& seed, double start,
                            double start_step, const OrbitSettings& settings,
                            const BranchSettings& branch);

}  // namespace oddsweep
