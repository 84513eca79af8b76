// Closed-form test functions of sensitivity analysis (docs/physics/sensitivity.md).
//
// Ishigami & Homma (1990), with x1, x2, x3 independent and uniform on [-pi, pi]:
//
//     f = sin x1 + a sin^2 x2 + b x3^4 sin x1
//     E f = a/2,  V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2
//     V1 = (1 + b pi^4/5)^2 / 2,  V2 = a^2/8,  V3 = 0,  V13 = 8 b^2 pi^8/225
//     S_i = V_i / V,  ST1 = (V1 + V13)/V,  ST2 = S2,  ST3 = V13/V
//
// (Sobol' & Levitan 1999; at a = 7, b = 0.1: S = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424,
// 0.2437). A linear form y = c0 + sum c_i x_i of independent inputs of variances s_i^2 has
// E y = c0 + sum c_i E x_i, V = sum c_i^2 s_i^2 and S_i = ST_i = c_i^2 s_i^2 / V: no
// interactions.
#include "sensitivity_models.hpp"

#include "declare.hpp"
#include "stateless_model.hpp"

#include <cmath>
#include <numbers>

namespace oddsweep::studies {

namespace {

struct IshigamiParameters {
  double x1, x2, x3, a, b;
};

struct IshigamiObservables {
  double f;
};

const ParameterTable<IshigamiParameters>& ishigami_parameters() {
  using P = IshigamiParameters;
  constexpr double pi = std::numbers::pi;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::x1, "x1", 0, "1", within(-pi, pi), "first input, uniform on [-pi, pi]")
          .add(&P::x2, "x2", 0, "1", within(-pi, pi), "second input, uniform on [-pi, pi]")
          .add(&P::x3, "x3", 0, "1", within(-pi, pi), "third input, uniform on [-pi, pi]")
          .add(&P::a, "a", 7, "1", any_value, "weight of sin^2 x2")
          .add(&P::b, "b", 0.1, "1", any_value, "weight of x3^4 sin x1");
  return table;
}

const QuantityTable<IshigamiObservables>& ishigami_observables() {
  using O = IshigamiObservables;
  static const QuantityTable<O> table = QuantityTable<O>().add(
      &O::f, "f", "1", "Ishigami function sin x1 + a sin^2 x2 + b x3^4 sin x1",
      "Ishigami function f");
  return table;
}

struct LinearParameters {
  double x1, x2, x3, c0, c1, c2, c3;
};

struct LinearObservables {
  double y;
};

const ParameterTable<LinearParameters>& linear_parameters() {
  using P = LinearParameters;
  static const ParameterTable<P> table = ParameterTable<P>()
                                             .add(&P::x1, "x1", 0, "1", any_value, "first input")
                                             .add(&P::x2, "x2", 0, "1", any_value, "second input")
                                             .add(&P::x3, "x3", 0, "1", any_value, "third input")
                                             .add(&P::c0, "c0", 0, "1", any_value, "offset")
                                             .add(&P::c1, "c1", 1, "1", any_value, "weight of x1")
                                             .add(&P::c2, "c2", 1, "1", any_value, "weight of x2")
                                             .add(&P::c3, "c3", 1, "1", any_value, "weight of x3");
  return table;
}

const QuantityTable<LinearObservables>& linear_observables() {
  using O = LinearObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>().add(&O::y, "y", "1", "c0 + c1 x1 + c2 x2 + c3 x3");
  return table;
}

template <class P, class O>
ModelInfo closed_form(std::string name, std::string summary, const ParameterTable<P>& parameters,
                      const QuantityTable<O>& observables, O (*evaluate)(const P&)) {
  ModelInfo info;
  info.name = std::move(name);
  info.summary = std::move(summary);
  info.parameters = parameters.specs();
  info.observables = observables.specs();
  info.create = [&parameters, &observables, evaluate](const ParameterValues& values) {
    std::vector<double> row(observables.specs().size());
    observables.write(evaluate(parameters.read(values)), row);
    return std::make_unique<StatelessModel>(std::move(row));
  };
  return info;
}

IshigamiObservables ishigami(const IshigamiParameters& p) {
  const double x3_squared = p.x3 * p.x3;
  return {std::sin(p.x1) + p.a * std::sin(p.x2) * std::sin(p.x2) +
          p.b * x3_squared * x3_squared * std::sin(p.x1)};
}

LinearObservables linear_form(const LinearParameters& p) {
  return {p.c0 + p.c1 * p.x1 + p.c2 * p.x2 + p.c3 * p.x3};
}

}  // namespace

ModelInfo ishigami_info() {
  return closed_form("ishigami",
                     "Ishigami function, the known answer of Sobol' indices: closed form "
                     "(docs/physics/sensitivity.md#ishigami)",
                     ishigami_parameters(), ishigami_observables(), ishigami);
}

ModelInfo linear_form_info() {
  return closed_form("linear_form",
                     "linear form c0 + sum c_i x_i, the known answer of propagated moments: "
                     "closed form (docs/physics/sensitivity.md#linear-form)",
                     linear_parameters(), linear_observables(), linear_form);
}

}  // namespace oddsweep::studies
