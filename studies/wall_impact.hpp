// A passive projectile against the odd wall (paper Fig. 4, Methods "Impact of an odd wall",
// "Experimental strains and vibrations"; docs/physics/odd-wall.md#impact): the outgoing angle
// alpha, the projectile's spin, the centre of vibration ell (Eq. (M64)), the mean shear strains S1,
// S2, and the series of Fig. 4b-d. The set-up and the observables are documented at the top of
// wall_impact.cpp.
#pragma once

#include "contact.hpp"
#include "disc.hpp"
#include "honeycomb_wall.hpp"
#include "lattice.hpp"
#include "registry.hpp"

#include <memory>
#include <span>
#include <vector>

namespace oddsweep::studies {

/// The rigid passive projectile: a disc launched straight down at the wall.
struct Projectile {
  double mass = 8.2;        ///< kg (Methods)
  double radius = 0.15;     ///< m
  double speed = 0.5;       ///< m/s, towards -y (Methods)
  double offset = 0.0;      ///< m: x of the launch line from the wall's mirror axis
  double start_gap = 1e-3;  ///< m: smallest gap to a vertex at t = 0
};

struct WallImpactSetup {
  WallShape shape;
  WallMaterial material = hardware_wall();
  Projectile projectile;
  ContactLaw contact{1e4, 5.0, 1e-4, 0.5, 1e-2};  ///< vertex-projectile and vertex-floor
  double window = 2.0;     ///< s: length of the observation window from the first contact
  VertexDiscChoice discs;  ///< the vertices' discs (disc.hpp: lattice_arms picks the arm)
};

/// One configured impact. Public so that tests can run walls of other sizes through it.
class WallImpact final : public LatticeModel {
 public:
  explicit WallImpact(const WallImpactSetup& setup);

  std::size_t state_size() const override { return lattice().state_size() + discs_.state_size(); }
  void initial_state(std::span<double> y) const override;
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override;
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override;
  std::optional<SparsityPattern> sparsity() const override;
  void sparse_jacobian(double t, std::span<const double> y,
                       std::span<double> values) const override;
  void series(double t, std::span<const double> y, std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;
  const VertexDiscs& discs() const { return discs_; }

  const WallImpactSetup& setup() const { return setup_; }
  const HexagonKinematics& kinematics() const { return kinematics_; }
  double axis() const { return axis_; }
  /// The projectile's centre height at t = 0, m.
  double start_height() const;

 private:
  WallImpactSetup setup_;
  HexagonKinematics kinematics_;
  double axis_;
  std::vector<int> motor_hinges_;
  Wall floor_;
  VertexDiscs discs_;
  ExtendedPattern pattern_;  ///< with discs: the lattice's and the discs' entries
  /// With discs: the rhs's and the Jacobian's contact terms at the rims (file comment).
  void add_contacts(std::span<const double> y, std::span<double> dydt, JacobianSink* sink) const;
};

/// `wall_impact`: the registered study. Its recorded series have the widths of the default
/// wall (rows = 5, columns = 10: 48 hexagons, 19 columns); other shapes run with scalar
/// observables only.
ModelInfo wall_impact_info();

}  // namespace oddsweep::studies
