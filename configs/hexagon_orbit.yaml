# The odd wheel's limit cycle as a result (docs/physics/lattice.md#odd-wheel; the cycle of
# configs/hexagon_cycle.yaml): the free hexagon at the calibrated hardware values and Q = 2.6,
# its cycle converged by shooting as a relative periodic orbit (the wheel turns on its cycle,
# so it closes up to a rotation, and up to a translation: the rotation is about the origin),
# and the branch of cycles followed in kappa_a from the Hopf point the threshold search locates.
# Known answers, each asserted by tests/studies/test_orbit_studies.cpp:
#   at kappa_a = 24e-3 and 30e-3 the orbit's amplitude equals the settled amplitude of
#     hexagon_cycle's transients within the transients' own convergence (their change between
#     two windows, ~3e-7), the cycle is stable, 7 trivial multipliers (time shift, 3 rigid
#     motions and their momenta) within 1e-4 of the unit circle (the Jordan blocks of a
#     symmetry and its momentum split by the square root of the integration's error: ~5e-5);
#   the branch starts at kappa_a,c = 21.843e-3 and near it A^2 grows at the slope l1 predicts
#     (336.7 rad^2/(N m/rad), configs/README.md "Hopf criticality").
study: hexagon_orbit
model: hexagon_wheel
description: >-
  Odd wheel at the calibrated hardware values and Q = 2.6: the S1-S2 limit cycle by shooting
  at three kappa_a, and its branch against kappa_a from the Hopf point.
parameters:
  kappa: 48.0e-3          # N m/rad, rubber-band hinge stiffness
  tau_max: 12.0e-3        # N m, motor saturation torque
  vertex_mass: 0.2        # kg, vertex mass
  a: 0.075                # m, bond length
  bond_stiffness: 1.0e5   # N/m: rigid bars
  poke_shape: 0           # a shear poke ...
  poke_amplitude: 0.2     # rad, of the order of the cycle
  poke_angle: 0.5         # rad, direction in (S1, S2)
constants:
  Q: 2.6                  # the hardware (Supplementary S2, Fig. S2C)
  inertia_ratio: 0.875    # I_cal / (m a^2) of the free block's symmetric mode (hexagon_cycle.yaml)
sweep:
  kappa_a: [0.024, 0.030, 0.040]
derived:
  Gamma: "sqrt(inertia_ratio * vertex_mass * a^2 * kappa) / Q"
record:
  jobs: [1]               # kappa_a = 30e-3: (S1, S2) over one period of its orbit
  series: [shear]
integrator:
  t_end: 15               # s: the observation of the observables on the orbit, as hexagon_cycle's
threshold:
  parameter: kappa_a
  bracket: [0.005, 0.045]
  criterion: growth_rate
  xtol: 1.0e-10
orbit:
  transient: 5            # s: the poke settles within a few seconds (hexagon_cycle.yaml)
  max_period: 2           # s: the period is ~0.44 s at threshold
  symmetries: [translation_x, translation_y, rotation]
  rtol: 1.0e-9
  atol: 1.0e-11
  tolerance: 1.0e-8
  continuation:
    bounds: [0.02, 0.04]
    step: 1.0e-3
    grid: 1.0e-3          # a point at every 1e-3 from 0.02 on: hexagon_cycle's grid values
    start_amplitude: 0.01
    max_points: 60
output: results/hexagon_orbit.h5
