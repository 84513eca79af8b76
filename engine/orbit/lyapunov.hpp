// The largest Lyapunov exponent of a model's flow, a return map of a section, and a drift
// rate with its interval: the evidence for a gait that is no periodic orbit.
//
// Benettin's method. A tangent vector v is carried with the state by the variational equation
//
//     x' = f(t, x),   v' = J(t, x) v,   J = d f / d x  (the model's own Jacobian)
//
// (CVODES forward sensitivities started from v: flow.hpp, Flow::carry). Every `renormalise`
// seconds tau, v(t_k + tau) = Phi(t_k + tau, t_k) v(t_k) is projected (below), its norm |v|
// taken, ln |v| accumulated after the transient and v set back to unit length. Over the
// duration D = M tau, M intervals,
//
//     lambda_1 = (1 / D) sum_k ln |v_k|,
//
// and its standard error by batch means: the M intervals cut into B consecutive batches of
// M / B, lambda_b the batch's own estimate, SE = s_b / sqrt(B) (s_b the batches' sample
// standard deviation; batches longer than the correlation time of the local stretching are
// independent), the interval lambda_1 +- t_{(1+c)/2, B-1} SE (Student's t). The transient is
// integrated the same way, v renormalised but nothing accumulated, so that v has turned onto
// the most expanding direction when the average starts (its misalignment decays at the gap
// lambda_1 - lambda_2). The norm is the Euclidean one of the motion's components (the last
// Model::quadratures() components, integrals nothing depends on, are set to 0 in v); every
// norm gives the same lambda_1 in the limit.
//
// Projected directions. Along the flow's own direction f(x) (the time shift) and along the
// generator t_j(x) = d g_j(s) x / ds of each continuous symmetry a perturbation neither grows
// nor decays on a bounded motion: their exponents are 0, and on a stable cycle or relative
// periodic orbit they, not the orbit's stability, are the largest. Those directions span a
// subspace that the tangent flow carries into itself (Phi f(x0) = f(x(t)); Phi t_j(x0) =
// t_j(x(t)), as g_j maps solutions to solutions), so the tangent flow acts on the quotient by
// it, whose exponents are the nontrivial ones. Projecting v orthogonally off the span at each
// renormalisation computes exactly that quotient's growth: with Q(t) the projector onto the
// span's orthogonal complement, Q(t3) Phi(t3, t2) Q(t2) Phi(t2, t1) = Q(t3) Phi(t3, t1) on the
// complement at t1, because Phi(t3, t2) maps the span at t2 into the span at t3, which Q(t3)
// removes. `project` names them ("time" and symmetries); none: the textbook exponent, 0 on
// a stable cycle. The flow's direction is skipped where |f| vanishes (at rest it spans
// nothing). A conserved quantity's direction is not projected (its perturbation grows at most
// linearly: exponent 0).
//
// Non-smooth models. The engine's events locate and observe; none of them changes the state,
// and every model's rhs is continuous in x, so v crosses an event unchanged: the saltation
// matrix S = I + (f+ - f-) n^T / (n . f-) of a switching surface with normal n is I where
// f+ = f-. Where the Jacobian has a kink (a contact's onset: contact laws smoothed to C1 or
// better, studies/contact.hpp) the variational equation has a bounded, piecewise continuous
// coefficient and v stays continuous. Not covered: a model whose rhs jumps (an unregularised
// Coulomb friction, an impact law that resets velocities) would need S at each switching, and
// this analysis would miss the jumps' contribution.
//
// Return map. The crossings of a section in one direction, each located between two samples
// (every sample_dt) on the cubic Hermite interpolant of the state (x and f at both samples;
// its error O(dt^4 |x''''|)) by bisection of the section's value: the hyperplane through the
// state after the transient normal to f there (the orbit seed's section: orbit.hpp), f less
// its components along the generators of the projected symmetries and the rate's (so that a
// state moved along a translation crosses where it did), crossed in the direction of f; or a
// level of one column of the model's series crossed rising or falling. Each crossing's time, state
// and drift coordinate (below) are kept: the successive values x_{n+1} against x_n (return times, a
// coordinate) show a fixed point or a finite set (a cycle), a closed curve (a torus:
// quasi-periodic) or a scattered cloud (chaos).
//
// Drift rate. For a translation g(s) x = x + s t (its generator t constant), the coordinate
// along it c(x) = t . x / |t|^2 moves by s when the state is moved by s, so that its rate is
// the drift (a wheel's speed along its profile: the centre of mass's progress). Its mean over
// the duration, (c(end) - c(start)) / D, with the batch means' standard error and interval as
// above, the same batches. A symmetry whose generator is not constant (a rotation) has no such
// coordinate: the rate is then NaN with a reason.
#pragma once

#include "flow.hpp"
#include "model.hpp"
#include "orbit.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

/// Where the return map cuts the flow (lyapunov.hpp, "Return map").
struct Section {
  bool hyperplane = true;  ///< the hyperplane through the state after the transient
  std::size_t column = 0;  ///< else: this column of the model's concatenated series row ...
  double level = 0;        ///< ... crossing this level
  int direction = +1;      ///< rising (+1) or falling (-1)
  std::size_t width = 0;   ///< the model's series row (ModelInfo::series, concatenated)
};

struct LyapunovSettings {
  FlowSettings flow;
  double transient = 0;    ///< s
  double duration = 0;     ///< s, a whole number of batches of intervals
  double renormalise = 1;  ///< s
  int batches = 10;
  double confidence = 0.95;
  double sample_dt = 0.01;  ///< s between the samples the section's crossings are located in
  bool project_time = false;
  Section section;
};

/// The mean of batch estimates with its standard error and interval.
struct BatchMean {
  double mean = kNaN;
  double standard_error = kNaN;
  double lower = kNaN, upper = kNaN;  ///< mean -+ t_{(1+c)/2, B-1} SE
  std::vector<double> batches;
};

/// The batches' mean, s / sqrt(B) and Student's interval at `confidence` (B >= 2).
BatchMean batch_mean(std::vector<double> batches, double confidence);

struct Lyapunov {
  bool ok = false;
  std::string reason;       ///< why not ok (an integration failed, ...)
  BatchMean exponent;       ///< lambda_1, 1/s
  long intervals = 0;       ///< renormalisations averaged
  BatchMean rate;           ///< drift along the rate's symmetry, its units per s
  std::string rate_reason;  ///< why the rate is NaN with a rate asked for
  std::vector<double> crossing_times;
  std::vector<double> crossing_drift;  ///< c(x) at each crossing (with a rate)
  Eigen::MatrixXd crossing_states;     ///< crossings x n
  long steps = 0;
};

/// Lambda_1 of `model` from its initial state (lyapunov.hpp), the directions of `projected`
/// and (settings.project_time) f taken out, the return map of settings.section and the drift
/// along `rate` (null: none). Never throws for a failed integration: that is the reason.
Lyapunov largest_lyapunov(const Model& model, const LyapunovSettings& settings,
                          std::span<const OrbitSymmetry> projected, const OrbitSymmetry* rate);

}  // namespace oddsweep
