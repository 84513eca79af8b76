# The odd wheel's limit cycle (docs/physics/lattice.md#odd-wheel; paper Fig. 2a-c): a free hexagon
# of six motorized vertices at the calibrated hardware values, swept through its Hopf threshold in
# kappa_a and along a damping axis, the quality factor Q of the calibrating linkage
# (Gamma = sqrt(m a^2 kappa)/Q, studies/hexagon_wheel.cpp says why Q belongs to the hinge). Known
# answers, each asserted by tests/studies/test_hexagon_wheel.cpp:
#   threshold (growth_rate, NLopt) kappa_a,c = 23.3512e-3 N m/rad at Q = 2.6, a Hopf crossing
#     at 14.310 rad/s; kappa_a,c Q is the same for every Q (kappa_a,c ~ Gamma: 30.357e-3 at
#     Q = 2, 17.347e-3 at Q = 3.5) and so is the Hopf frequency, 14.310 rad/s;
#   beyond it the cycle appears continuously (A^2 grows linearly from kappa_a,c: the
#     hexagon's geometry makes the Hopf bifurcation supercritical) and ~2% above it the motors
#     saturate: A = 0.414 rad at kappa_a = 30e-3, whatever the poke;
#   (S1, S2) turns clockwise for kappa_a > 0 (rotation_sense -1), period 0.434 s;
#   the motors' work per cycle equals the dissipated energy per cycle (0.0889 J at 30e-3);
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
  m: 0.2                  # kg, vertex mass
  a: 0.075                # m, bond length
  k: 1.0e5                # N/m: rigid bars, k a^2/kappa = 1.2e4
  poke_shape: 0           # a shear poke ...
  poke_amplitude: 0.2     # rad, of the order of the cycle: it settles within a few seconds
  poke_angle: 0.5         # rad, direction in (S1, S2)
sweep:
  Q: [2.0, 2.6, 3.5]                    # 2.6: the hardware (Supplementary S2, Fig. S2C)
  kappa_a: {linspace: [0, 0.04, 41]}    # N m/rad, step 1e-3; the experiments reach 22e-3
derived:
  Gamma: "sqrt(m * a^2 * kappa) / Q"    # N m s/rad, hinge damping of the calibrated linkage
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
