# The odd block's limit cycle as a result (docs/physics/odd-block.md#limit-cycle; paper Eq. (3)):
# at every drive ratio xi the periodic orbit is converged by shooting from a short transient,
# with its Floquet multipliers and the model's observables on it, in the /orbit group.
# Known answers, each asserted by tests/studies/test_orbit_studies.cpp:
#   for xi >= 1 (here 1.05 .. 2) a stable cycle of radius z_lim = tau_max/Gamma sqrt(I/kappa)
#     = 0.650 rad and period 2 pi sqrt(I/kappa) = 0.9619 s, both to 1e-8, its trivial
#     multiplier within 1e-8 of 1, the observable `amplitude` on it z_lim to 1e-8;
#   for xi = 0.5 no cycle: the job's orbit is not converged and says why (the transient's
#     spiral seeds Newton, which ends at the rest state), and the sweep goes on.
study: odd_block_orbit
model: odd_block
description: >-
  Odd block at the calibrated hardware values: the saturated limit cycle of Eq. (3) converged
  by shooting at every drive ratio, with its Floquet multipliers.
parameters:
  kappa: 48.0e-3                 # N m/rad, rubber-band hinge stiffness
  tau_max: 12.0e-3               # N m, motor saturation torque
  I: 1.125e-3                    # kg m^2 = m a^2, m = 0.2 kg, a = 0.075 m
  Gamma: 2.8263343185959745e-3   # N m s/rad = sqrt(I kappa)/Q with Q = 2.6
  z0: 0.6                        # rad: started near the cycle (from rest, unsaturated)
sweep:
  xi: [0.5, 1.05, 1.5, 2.0]
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
record:
  jobs: [2]                      # xi = 1.5: its transient (/series) and its orbit (/orbit/series)
  series: [z]
integrator:
  t_end: 20                      # s: the sweep's transients, and the orbit's observation
orbit:
  transient: 30                  # s before the seed: at xi = 1.05 the unsaturated motion grows
                                 # at Re s_+ = 0.06/s for ~11 s, then relaxes at Gamma/(2I) = 1.26/s
  max_period: 3                  # s: the seed's first return, about one natural period 0.96 s
  tolerance: 1.0e-10
output: results/odd_block_orbit.h5
