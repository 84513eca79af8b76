// Periodic orbits of a model by shooting, and their Floquet stability.
//
// A cycle of x' = f(x) is a state x0 and a period T with phi_T(x0) = x0; a relative periodic
// orbit closes up to a symmetry g(s) of the equations (f(g x) = Dg f(x)): phi_T(x0) = g(s) x0,
// its drift s / T exact (a wheel's speed). The symmetry may have a discrete part too, a map G
// of the equations that no continuous group reaches (a wheel rolled by one face on a straight
// profile is itself with its vertices relabelled by one: G, commuting with the translation
// along the profile), taken k times per period: phi_T(x0) = g(s) G^k x0, k fixed (a wheel
// whose one face does not close may close after k faces). Newton solves, for z = (x0, T, s),
//
//     r(z) = G^-k g(-s) phi_T(x0) - x0 = 0                     (n - q equations)
//     f(x_ref) . (x0 - x_ref) = 0                              (phase: no slide along the orbit)
//     t_j(x_ref) . (x0 - x_ref) = 0,  t_j = d g_j(s) x / ds    (one per symmetry: no slide along
//     it)
//
//     H_c(x0) = h_c (the seed's level, or a given one)         (one per conserved quantity)
//
// with x_ref the seed, on the motion only: the last q unknowns, quadratures that nothing
// depends on (Model::quadratures), are integrated but neither closed nor solved for (they
// accumulate over a period: motor work, time integrals). Its matrix is
//
//     [ Dg(-s) Phi - I   Dg(-s) f(phi_T(x0))   d(g(-s) phi_T)/ds ]
//     [ f(x_ref)^T       0                     0                ]
//     [ t_j(x_ref)^T     0                     0                ]
//
// with Phi = d phi_T / d x0 from the variational equations (flow.hpp: CVODES sensitivities with
// the model's Jacobian; finite differences of the flow only as a fallback, `monodromy`). A
// quantity the flow conserves (a free body's angular momentum) makes the rows r dependent and
// the cycles a family along it: its row H_c fixes the member (without it Newton's steps drift
// along the family: the wheel found would spin). The system is then solved in least squares
// (complete orthogonal decomposition, least norm where still rank deficient). Steps that do
// not reduce |r| are halved. The matrix is formed (a shot with the sensitivities, tens of
// plain shots' CPU) at the seed, again where a step leaves more than 0.9 of |r| or where the
// halvings fail or after 8 updates, and at the converged iterate for one last Newton step
// (quadratic) and at its end for the multipliers; in between, each plain shot updates the closing
// rows by Broyden's rank-one secant (the rows below them are exact).
//
// with Dg(-s) the derivative of the whole pull-back G^-k g(-s) (differences: exact for the
// linear and affine maps of translations, rotations and relabellings up to rounding).
//
// Floquet multipliers: the eigenvalues of the monodromy matrix M = D(G^-k g(-s)) Phi(T) (motion
// block), the linearised map of one period followed by the pull-back, whose powers are the
// growth of a perturbation over periods. The time shift gives one multiplier 1 (eigenvector
// f(x0)), each continuous symmetry and each conserved quantity one more (a translation that G
// leaves alone, as the wheel's along its profile, has exactly 1): `trivial` of them are the
// trivial ones, first the one nearest 1 (the time shift's, exactly 1 on every orbit), then
// those closest to the unit circle (on a relative periodic orbit they lie on it but not all at
// 1: a translation turned by the orbit's rotation s has e^{+-i s}; a Jordan block of a
// symmetry and its momentum splits by the square root of the integration's error), a complex
// one with its conjugate or not at all. (By the circle alone, a nontrivial multiplier on it, a
// pair at a torus bifurcation or -1 at a period doubling, could take the time shift's place
// wherever the integration puts it closer.) The cycle is stable when every other one lies
// inside the unit circle by `stability_margin`, unstable when one lies outside by as much,
// critical (at a bifurcation) otherwise. With `segments` > 1 the orbit is converged by
// multiple shooting instead (multiple_shooting.hpp), its multipliers those of the product of
// the segments' matrices.
#pragma once

#include "flow.hpp"
#include "model.hpp"
#include "registry.hpp"

#include <Eigen/Core>

#include <functional>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

/// A one-parameter group of symmetries of the model's equations: apply(s, x, out) writes
/// g(s) x (g(0) = identity, g(s) g(r) = g(s + r)).
struct OrbitSymmetry {
  std::string name;
  std::function<void(double s, std::span<const double> x, std::span<double> out)> apply;
};

/// d g(s) x / ds at s = 0, the symmetry's generator at x (central differences: exact for the
/// affine maps of translations, rotations and relabellings up to rounding).
Eigen::VectorXd symmetry_tangent(const OrbitSymmetry& symmetry, const Eigen::VectorXd& x);

/// The discrete part of the closing, G^power (the model's Model::apply_discrete_symmetry):
/// apply(k, x, out) writes G^k x for any integer k. power 0: none.
struct DiscreteSymmetry {
  std::function<void(int power, std::span<const double> x, std::span<double> out)> apply;
  int power = 0;
};

/// A quantity the flow conserves, H(x), with its gradient: a cycle of a family along H (a
/// free wheel's angular momentum) is the one at a given level, by default the seed's.
struct OrbitInvariant {
  std::function<double(const Eigen::VectorXd& x)> value;
  std::function<Eigen::VectorXd(const Eigen::VectorXd& x)> gradient;  ///< full state size
  /// The level the cycle keeps; NaN: the seed's (a branch keeps its Hopf point's rest value,
  /// as a cycle born there does).
  double level = kNaN;
};

/// The conserved quantities a model declares in its linearisation (Linearisation::
/// conserved_gradients and conserved_hessians at rest_state), as the quadratic forms
/// H(x) = g . d + d^T H d / 2, d = x - x*: exact for momenta and angular momenta (linear and
/// bilinear in the state). None when the model has no linearisation or declares none.
std::vector<OrbitInvariant> conserved_invariants(const Model& model);

enum class MonodromyMethod {
  sensitivities,       ///< variational equations, CVODES forward sensitivities (default)
  finite_differences,  ///< central differences of the flow, 2 (n - q) shots per matrix
};

struct OrbitSettings {
  FlowSettings flow;
  /// Newton stops when max |r| <= tolerance (1 + max |x0|) and the last step was as small.
  double tolerance = 1e-9;
  int max_iterations = 40;
  MonodromyMethod monodromy = MonodromyMethod::sensitivities;
  double stability_margin = 1e-6;  ///< distance from the unit circle of a critical multiplier
  /// Shooting segments per period: 1 one shot (this header's system), m > 1 multiple shooting
  /// (multiple_shooting.hpp).
  int segments = 1;
};

/// Where a Newton solve starts: a state on or near the orbit, its period, the symmetries'
/// shifts over one period (empty: 0).
struct OrbitSeed {
  Eigen::VectorXd state;
  double period = 0;
  std::vector<double> shifts;
  std::string source;  ///< "transient", "hopf", "branch", ... (stored with the result)
  /// The seed's guess of the whole orbit, x(t) for t in [0, period): where multiple shooting
  /// starts its segments (empty: the flow from `state`, which a strongly unstable orbit
  /// leaves within a period).
  std::function<Eigen::VectorXd(double t)> curve = {};
};

enum class OrbitStatus {
  converged,           ///< Newton converged on a cycle
  not_converged,       ///< max_iterations without meeting the tolerance, or a stalled step
  integration_failed,  ///< a shot failed (the reason says where and why)
  equilibrium,         ///< converged on a rest state (f(x0) T vanishes): no cycle here
  no_seed,             ///< no seed (no return to the section in the transient)
};
/// "converged", "not_converged", "integration_failed", "equilibrium", "no_seed".
const char* orbit_status_name(OrbitStatus status);

enum class Stability { not_computed, stable, unstable, critical };
/// "", "stable", "unstable", "critical".
const char* stability_name(Stability stability);

struct Orbit {
  OrbitStatus status = OrbitStatus::not_converged;
  std::string reason;  ///< why it is not converged; empty when it is
  std::string source;  ///< the seed's
  int iterations = 0;
  double residual = kNaN;  ///< max |r| at the end
  Eigen::VectorXd state;   ///< x0 on the orbit (quadratures at the seed's values)
  double period = kNaN;
  std::vector<double> shifts;        ///< the symmetries' shifts over one period
  int rolls = 0;                     ///< k of the discrete symmetry G^k it closes on
  Eigen::MatrixXd monodromy;         ///< (n - q) x (n - q)
  Eigen::VectorXcd multipliers;      ///< descending modulus
  std::vector<char> trivial;         ///< per multiplier: one of the `trivial` closest to |mu| = 1
  double trivial_deviation = kNaN;   ///< max ||mu| - 1| over the trivial multipliers
  double largest_nontrivial = kNaN;  ///< max |mu| over the others (0 when none)
  Stability stability = Stability::not_computed;
  long steps = 0;  ///< integration steps of every shot
  bool converged() const { return status == OrbitStatus::converged; }
};

/// Converges the orbit from `seed` by Newton (the header's system). Never throws for a
/// failure of the solve or of an integration: that is the result's status and reason.
/// `trivial`: the multipliers taken as trivial, at least 1 (the time shift) plus one per
/// symmetry and per conserved quantity.
Orbit converge_orbit(const Model& model, const OrbitSeed& seed, const OrbitSettings& settings,
                     std::span<const OrbitSymmetry> symmetries, int trivial,
                     std::span<const OrbitInvariant> invariants = {},
                     const DiscreteSymmetry& discrete = {});

/// The monodromy matrix of the flow from x0 over T by central differences of the flow (the
/// fallback, and the check of the sensitivities), with relative step `step`.
Eigen::MatrixXd monodromy_by_differences(const Model& model, const FlowSettings& settings,
                                         const Eigen::VectorXd& x0, double period, double step);

/// The seed a transient gives: the model's initial state integrated for `transient` s, then
/// the first return, within `max_period`, to the hyperplane through that state normal to
/// f(x) (crossing it the same way). status no_seed (in `why`) when there is none.
/// With a discrete symmetry (power != 0) the state returns shifted and relabelled, never to
/// its section: the seed is then the closest relative return within max_period, the t and
/// shifts s that minimise |G^-k g(-s) x(t) - x(0)| (s by Gauss-Newton at each of the samples,
/// from the previous sample's), no_seed when it is the window's end.
OrbitSeed transient_seed(const Model& model, const FlowSettings& settings, double transient,
                         double max_period, std::string& why,
                         std::span<const OrbitSymmetry> symmetries = {},
                         const DiscreteSymmetry& discrete = {});

/// How the model's observables are evaluated on an orbit: its own observer fed the orbit's
/// exactly periodic continuation (header of orbit.cpp) at t = k sample_dt up to t_end.
struct OrbitObservation {
  double sample_dt = 0.01;
  double t_end = 10;
};

/// The model's observables (its table's order) on a converged orbit: the observer sees the
/// orbit's states, one period integrated once and continued periodically (quadratures adding
/// their increase per period, symmetries applied per period), at every sample time and every
/// event of the model's table. Throws IntegrationError when the period's integration fails.
std::vector<double> orbit_observables(const Model& model, const ModelInfo& info, const Orbit& orbit,
                                      const FlowSettings& settings,
                                      const OrbitObservation& observation,
                                      std::span<const OrbitSymmetry> symmetries,
                                      const DiscreteSymmetry& discrete = {});

/// Samples per period of orbit_series.
inline constexpr int kOrbitSeriesSamples = 200;

/// The model's series (its table's columns, concatenated) on a converged orbit at
/// t = k T / kOrbitSeriesSamples, k = 0 .. kOrbitSeriesSamples (one period, both ends), row by
/// row; `times` gets those t. Throws IntegrationError when the integration fails.
std::vector<double> orbit_series(const Model& model, const ModelInfo& info, const Orbit& orbit,
                                 const FlowSettings& settings, std::vector<double>& times);

}  // namespace oddsweep
