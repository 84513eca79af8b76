# The odd block's limit cycle seen by its Lyapunov exponent (engine/orbit/lyapunov.hpp) beside
# its Floquet multipliers (docs/physics/odd-block.md#limit-cycle; configs/odd_block_orbit.yaml):
# at each drive ratio xi >= 1 the orbit is converged by shooting, and from the same start a
# tangent vector is carried along 60 s of the settled cycle with the model's Jacobian, the
# flow's own direction (the time shift, exponent 0) projected out at each renormalisation.
# Known answers, each asserted by tests/postprocess/test_lyapunov.py:
#   the largest nontrivial exponent is ln |mu| / T of the orbit's largest nontrivial Floquet
#     multiplier (one results file, both groups) within 1e-6 1/s (-1.2444 1/s, |mu| = 0.302
#     per T = 0.9619 s, at every xi: the motor saturated on the cycle), its batch-means error
#     below 1e-8 1/s;
#   the return map (the hyperplane through the state after the transient, normal to the flow)
#     is a fixed point: every crossing the same state to 1e-5, one period T apart to 1e-6 s;
#   the same values on one thread and on two.
study: odd_block_lyapunov
model: odd_block
description: >-
  Odd block at the calibrated hardware values: the largest nontrivial Lyapunov exponent of
  the saturated limit cycle against its Floquet multiplier, and its return map.
parameters:
  kappa: 48.0e-3                 # N m/rad, rubber-band hinge stiffness
  tau_max: 12.0e-3               # N m, motor saturation torque
  I: 1.125e-3                    # kg m^2 = m a^2, m = 0.2 kg, a = 0.075 m
  Gamma: 2.8263343185959745e-3   # N m s/rad = sqrt(I kappa)/Q with Q = 2.6
  z0: 0.6                        # rad: started near the cycle
sweep:
  xi: [1.05, 1.5, 2.0]
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
integrator:
  t_end: 20                      # s: the sweep's transients, and the orbit's observation
orbit:
  transient: 30                  # s (odd_block_orbit.yaml: the unsaturated growth at xi = 1.05)
  max_period: 3                  # s
  tolerance: 1.0e-10
lyapunov:
  transient: 30                  # s: the same start settles onto the cycle
  duration: 60                   # s: 10 batches of 6 s (about six periods each)
  renormalise: 1                 # s
  project: [time]                # the time shift's zero exponent
  rtol: 1.0e-10
  atol: 1.0e-12
output: results/odd_block_lyapunov.h5
