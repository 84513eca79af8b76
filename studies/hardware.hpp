// The measured values of the robots, in one place: every model's defaults take them from here
// (docs/physics/lattice.md; paper, Methods).
#pragma once

#include <numbers>

namespace oddsweep::studies::hardware {

/// Mass of one robotic vertex, kg.
inline constexpr double kVertexMass = 0.2;
/// Length of a bar (the arm of a hinge), m.
inline constexpr double kArm = 0.075;
/// Contact radius of a vertex (50 mm diameter), m.
inline constexpr double kVertexRadius = 0.025;
/// Moment of inertia of a vertex about its axis, kg m^2: a uniform cylinder of the vertex's
/// mass and radius, m r_v^2 / 2 (docs/physics/climbing-wheel.md#vertex-discs).
inline constexpr double kVertexDiscInertia = 0.5 * kVertexMass * kVertexRadius * kVertexRadius;
/// Rest angle of a hinge of a hexagonal cell, rad.
inline constexpr double kRestAngle = 2 * std::numbers::pi / 3;
/// Moment of inertia of a hinge, m a^2, kg m^2.
inline constexpr double kHingeInertia = kVertexMass * kArm * kArm;
/// Passive hinge bending stiffness of the calibrated block, N m/rad.
inline constexpr double kHingeStiffness = 48e-3;
/// Motor saturation torque, N m.
inline constexpr double kMotorSaturation = 12e-3;
/// Quality factor of the free block's symmetric mode: the damping is sqrt(I kappa) / Q.
inline constexpr double kQuality = 2.6;

}  // namespace oddsweep::studies::hardware

namespace oddsweep::studies::projectile_fit {

/// The paper's fit of the odd projectile (Methods): hinge stiffness, N m/rad, and hinge
/// damping, N m s/rad.
inline constexpr double kHingeStiffness = 20e-3;
inline constexpr double kHingeDamping = 4e-3;

}  // namespace oddsweep::studies::projectile_fit
