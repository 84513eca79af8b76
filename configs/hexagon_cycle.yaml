# The odd wheel's limit cycle (docs/physics/lattice.md#odd-wheel; paper Fig. 2a-c): a free hexagon of six
# motorized vertices at the calibrated hardware values, swept through its Hopf threshold in
# kappa_a and along a damping axis, the quality factor Q of the calibration's mode. Q = 2.6 was
# measured on the building block (Supplementary S2, Fig. S2C); the hinge damping that gives the
# free block's symmetric mode that Q is Gamma = sqrt(I_cal kappa)/Q with I_cal = 7/8 m a^2
# (studies/hexagon_wheel.cpp, "The hinge damping"). The clamped-arm reading, I_cal = m a^2, is
# configs/hexagon_cycle_arm.yaml.
# Known answers, each asserted by tests/studies/test_hexagon_wheel.cpp:
#   threshold (growth_rate, NLopt) kappa_a,c = 21.843e-3 N m/rad at Q = 2.6, a Hopf crossing at
#     14.310 rad/s: sqrt(7/8) of the clamped arm's 23.3512e-3 (kappa_a,c ~ Gamma, exact for
#     rigid bars), inside the experiments' |kappa_a| <= 22e-3; kappa_a,c Q is the same for
#     every Q and so is the Hopf frequency;
#   beyond it the cycle appears continuously (A^2 grows linearly from kappa_a,c: the
#     hexagon's geometry makes the Hopf bifurcation supercritical) and ~2% above it the motors
#     saturate; the amplitude at kappa_a = 30e-3 does not depend on the poke;
#   (S1, S2) turns clockwise for kappa_a > 0 (rotation_sense -1);
#   the motors' work per cycle equals the dissipated energy per cycle;
#   the breathing mode B stays zero on the cycle.
study: hexagon_cycle
model: hexagon_wheel
description: >-
  Odd wheel (hexagon of six motorized vertices) at the calibrated hardware values: amplitude,
  phase velocity, period, breathing mode and motor work of the S1-S2 limit cycle against
  kappa_a, for three hinge quality factors; the Hopf threshold in kappa_a against Q.
parameters:
  kappa: 48.0e-3          # N m/rad, rubber-band hinge stiffness
  tau_max: 12.0e-3        # N m, motor saturation torque
  vertex_mass: 0.2            # kg, vertex mass
  a: 0.075                # m, bond length
  bond_stiffness: 1.0e5         # N/m: rigid bars, k a^2/kappa = 1.2e4
  poke_shape: 0           # a shear poke ...
  poke_amplitude: 0.2     # rad, of the order of the cycle: it settles within a few seconds
  poke_angle: 0.5         # rad, direction in (S1, S2)
constants:
  # I_cal / (m a^2) of the free block's symmetric mode at the rest angle 2 pi/3:
  # sin^2(2 pi/3) + cos^2(2 pi/3)/2 = 7/8 (closed form, studies/hexagon_wheel.cpp)
  inertia_ratio: 0.875
sweep:
  Q: [2.0, 2.6, 3.5]                    # 2.6: the hardware (Supplementary S2, Fig. S2C)
  kappa_a: {linspace: [0, 0.04, 41]}    # N m/rad, step 1e-3; the experiments reach 22e-3
derived:
  Gamma: "sqrt(inertia_ratio * vertex_mass * a^2 * kappa) / Q"   # N m s/rad: 2.644e-3 at Q = 2.6
integrator:
  t_end: 15               # s: poke -> cycle (~5 s) and the 3 s window of the observables
record:
  jobs: [61, 65, 71]      # Q = 2.6 with kappa_a = 20e-3 (decays), 24e-3, 30e-3 (cycles)
  series: [shear, breathing, dtheta]
threshold:
  parameter: kappa_a
  bracket: [0.005, 0.045]
  criterion: growth_rate
  xtol: 1.0e-10
output: results/hexagon_cycle.h5
