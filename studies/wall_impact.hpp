// A passive projectile against the odd wall (paper Fig. 4, Methods "Impact of an odd wall",
// "Experimental strains and vibrations"; docs/physics/odd-wall.md#impact): the outgoing angle
// alpha, the projectile's spin, the centre of vibration ell (Eq. (M64)), the mean shear strains S1,
// S2, and the series of Fig. 4b-d. The set-up and the observables are documented at the top of
// wall_impact.cpp.
#pragma once

#include "contact.hpp"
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
  double window = 2.0;  ///< s: length of the observation window from the first contact
};

/// One configured impact. Public so that tests can run walls of other sizes through it.
class WallImpact final : public LatticeModel {
 public:
  explicit WallImpact(const WallImpactSetup& setup);

  void series(double t, std::span<const double> y, std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;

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
};

/// `wall_impact`: the registered study. Its recorded series have the widths of the default
/// wall (rows = 5, columns = 10: 48 hexagons, 19 columns); other shapes run with scalar
/// observables only.
ModelInfo wall_impact_info();

}  // namespace oddsweep::studies
