// Geometries of hinged vertex lattices: the plain tables a lattice model is built from.
//
// A geometry lists
//   vertices  position at rest (m), mass (kg), contact radius (m), and which coordinates are
//             held fixed (anchors; a vertex with only y fixed slides along x);
//   bonds     (i, j) with rest length a (m);
//   hinges    (i, j, l) with apex j and rest angle theta0, where the signed angle is
//                 theta = atan2(cross(r_l - r_j, r_i - r_j), dot(r_l - r_j, r_i - r_j)),
//             the angle turning counter-clockwise from the arm to l to the arm to i
//             (docs/physics/lattice.md#hinges). Along a ring listed counter-clockwise, i is
//             the previous and l the next vertex, so interior angles of convex rings are positive;
//   motor rings ordered lists of hinges whose odd motors couple neighbours,
//                 tau_a_j = clip(kappa_a (dtheta_{j-1} - dtheta_{j+1}), -tau_max, tau_max)
//             (Eq. (M1)). A closed ring wraps around; in an open one the missing neighbour of an
//             end hinge contributes nothing, so an open ring of two hinges is exactly Eq. (1):
//             tau_1 = -kappa_a dtheta_2, tau_2 = +kappa_a dtheta_1.
//
// The builders below give the paper's geometries: an open chain, a ring of N (hexagon: odd
// wheel, N = 12: projectile) and a honeycomb patch (odd wall). Every builder returns rest
// lengths and rest angles equal to those of its own positions, so the rest state is force
// free. mirror() reflects a geometry about a vertical line, keeping the meaning of signed
// angles and of the motor order (see there): the tool for the kappa_a -> -kappa_a symmetry.
#pragma once

#include "hardware.hpp"

#include <cstddef>
#include <numbers>
#include <vector>

namespace oddsweep::studies {

struct Vertex {
  double x = 0.0;                           ///< rest position, m
  double y = 0.0;                           ///< rest position, m
  double mass = hardware::kVertexMass;      ///< kg
  double radius = hardware::kVertexRadius;  ///< contact radius, m
  bool fixed_x = false;                     ///< x held at its rest value (anchor)
  bool fixed_y = false;                     ///< y held at its rest value (anchor)
  bool anchored() const { return fixed_x && fixed_y; }
};

struct Bond {
  int i = 0, j = 0;
  double rest_length = 0.0;  ///< a, m
};

struct Hinge {
  int i = 0, j = 0, l = 0;  ///< previous arm end, apex, next arm end
  double rest_angle = 0.0;  ///< theta0, rad, in (0, 2 pi)
};

struct MotorRing {
  std::vector<int> hinges;  ///< indices into Geometry::hinges, in ring order 1..n
  bool closed = true;       ///< the last hinge neighbours the first
};

struct Geometry {
  std::vector<Vertex> vertices;
  std::vector<Bond> bonds;
  std::vector<Hinge> hinges;
  std::vector<MotorRing> motor_rings;
};

/// Throws ModelError naming the first inconsistency: an index out of range, a bond of
/// non-positive length or joining a vertex to itself, a duplicate bond, a hinge whose arms
/// are not bonds, a non-positive mass or negative radius, a motor ring with a repeated or
/// unknown hinge, a hinge in two rings, a closed ring of fewer than 3 hinges.
void validate(const Geometry& geometry);

/// Signed angle theta of hinge (i, j, l) at the given positions (convention above), in
/// (-pi, pi].
double hinge_angle(const Geometry& geometry, const Hinge& hinge);

/// Open chain of `interior_angles.size() + 2` vertices with bonds of length a. Vertex 0 sits
/// at the origin, bond 0 points along +x, and at vertex j the chain turns left by
/// pi - theta_j, so theta_j is the signed angle of hinge (j-1, j, j+1) (pi: straight).
/// One hinge per interior vertex; `motorized` makes them one open motor ring.
Geometry open_chain(const std::vector<double>& interior_angles, double a, double mass,
                    bool motorized);

/// Ring of N vertices, counter-clockwise, bonds of length a, on the circle of radius
/// a / (2 sin(pi/N)) about (cx, cy). Vertex k sits at polar angle
/// phase + 2 pi k / N; the default phase puts bond (0, 1) horizontal at the bottom (the face
/// the odd wheel rolls on). Hinge k = (k-1, k, k+1) with rest angle (N-2) pi / N;
/// `motorized` makes hinges 0..N-1 one closed motor ring.
Geometry ring(int n, double a, double mass, bool motorized, double cx = 0.0, double cy = 0.0);
Geometry ring(int n, double a, double mass, bool motorized, double cx, double cy, double phase);
/// The default phase of ring(): -pi/2 - pi/N.
double ring_default_phase(int n);

/// Which hexagons of a honeycomb carry motors.
enum class ActiveHexagons {
  none,
  symmetric_class,  ///< the one colour class of the 3-colouring mapped onto itself by mirror
};

struct HoneycombOptions {
  int rows = 1;               ///< rows of hexagons, bottom row first
  int columns = 1;            ///< hexagons in the even rows (0, 2, ...); odd rows have one less
  double a = hardware::kArm;  ///< bond length, m
  double mass = hardware::kVertexMass;  ///< vertex mass, kg
  ActiveHexagons active = ActiveHexagons::symmetric_class;
  bool anchor_bottom = false;  ///< anchor the lowest vertices (both coordinates)
};

/// Honeycomb patch of pointy-top hexagons of side a: even rows hold `columns` hexagons, odd
/// rows `columns - 1` shifted right by half a hexagon, rows 1.5 a apart, so the patch is
/// exactly mirror symmetric about x = sqrt(3) a (columns - 1) / 2 (hexagon (row 0, column 0)
/// is centred at the origin). Vertices are listed bottom to top, left to right within a
/// height. Every vertex of degree 3 carries three hinges (one per pair of neighbouring arms,
/// rest 2 pi / 3), every vertex of degree 2 one (the angle inside its hexagon). With
/// ActiveHexagons::symmetric_class, each hexagon of the mirror-invariant colour class of the
/// 3-colouring is a closed motor ring of its 6 interior hinges, counter-clockwise starting at
/// its top vertex; hexagons of one colour share no vertex, so no vertex carries two motors.
Geometry honeycomb(const HoneycombOptions& options);

/// Centres of the honeycomb's hexagons (x, y pairs), in the builder's order (bottom row first,
/// left to right), and the vertex indices of each, counter-clockwise from the top vertex.
struct HoneycombCells {
  std::vector<double> centres;             ///< 2 per hexagon, m
  std::vector<std::vector<int>> vertices;  ///< 6 per hexagon
  std::vector<int> colour;                 ///< 0, 1, 2: the 3-colouring
};
HoneycombCells honeycomb_cells(const HoneycombOptions& options);

/// Mirror image about the line x = x0: x -> 2 x0 - x for every vertex. Reflection reverses
/// orientation, so every hinge (i, j, l) becomes (l, j, i) (its signed angle is then again the
/// same positive angle, with the same rest angle) and every motor ring is listed in reverse
/// order (so that rings listed counter-clockwise stay counter-clockwise). Vertex, bond and
/// hinge indices are unchanged. With these conventions the mirror image of a motion of
/// (geometry, kappa_a) is a motion of (mirror(geometry), -kappa_a): reversing the ring order
/// swaps j-1 and j+1 in Eq. (M1) (docs/physics/lattice.md#mirror).
Geometry mirror(const Geometry& geometry, double x0);

}  // namespace oddsweep::studies
