# The odd wheel's Hopf threshold with the other reading of the damping calibration
# (studies/hexagon_wheel.cpp, "The hinge damping"): Q = 2.6 taken as the quality factor of one
# hinge whose one arm is clamped and whose other arm swings its vertex, I_cal = m a^2, so
# Gamma = sqrt(m a^2 kappa)/Q = 2.826e-3 N m s/rad at Q = 2.6. The study's default reading,
# the free block (I_cal = 7/8 m a^2), is configs/hexagon_cycle.yaml. Known answers, asserted
# by tests/studies/test_hexagon_wheel.cpp:
#   threshold (growth_rate, NLopt) kappa_a,c = 23.3512e-3 N m/rad at Q = 2.6 (the free
#     block's 21.843e-3 times sqrt(8/7)), above the experiments' 22e-3; kappa_a,c Q the same
#     for every Q; the Hopf frequency 14.310 rad/s whatever Q;
#   at kappa_a = 22e-3 (the experiments') the poked wheel returns to rest (regime 0) at
#     Q = 2 and 2.6 and cycles (regime 1) at Q = 3.5, where kappa_a,c = 17.347e-3; with the
#     free block's damping at Q = 2.6 its rest state is unstable there (growth rate > 0).
study: hexagon_cycle_arm
model: hexagon_wheel
description: >-
  Odd wheel at the hardware values with the hinge damping of a clamped-arm reading of Q = 2.6:
  the Hopf threshold in kappa_a against Q, and the wheel at the experiments' kappa_a = 22e-3.
parameters:
  kappa: 48.0e-3          # N m/rad, rubber-band hinge stiffness
  tau_max: 12.0e-3        # N m, motor saturation torque
  vertex_mass: 0.2            # kg, vertex mass
  a: 0.075                # m, bond length
  bond_stiffness: 1.0e5         # N/m: rigid bars
  poke_shape: 0           # a shear poke ...
  poke_amplitude: 0.2     # rad, of the order of the cycle
  poke_angle: 0.5         # rad, direction in (S1, S2)
  kappa_a: 22.0e-3        # N m/rad, the experiments' largest
constants:
  inertia_ratio: 1.0      # I_cal / (m a^2): the clamped arm
sweep:
  Q: [2.0, 2.6, 3.5]
derived:
  Gamma: "sqrt(inertia_ratio * vertex_mass * a^2 * kappa) / Q"   # N m s/rad: 2.826e-3 at Q = 2.6
integrator:
  t_end: 30               # s: the slow decay just below threshold, then the 3 s window
threshold:
  parameter: kappa_a
  bracket: [0.005, 0.045]
  criterion: growth_rate
  xtol: 1.0e-10
output: results/hexagon_cycle_arm.h5
