# The climbing odd wheel's band over what the paper does not measure
# (docs/physics/climbing-wheel.md#the-band): the wheel of configs/climbing_wheel.yaml from rest
# on the paper's 5 deg profile at calibrated values, with the contact damping c_c and the
# friction coefficient mu swept over their physical band, not tuned: c_c from 1 to 30 N s/m
# (a vertex's restitution on the profile e = exp(-pi zeta / sqrt(1 - zeta^2)), zeta =
# c_c / (2 sqrt(k_c m)): 0.95 to 0.23) and mu from 0.5 to 1.5 (a soft silicone on a hard
# surface). Known answers (tests/postprocess/test_climbing_wheel.py): the band's speeds of
# docs/physics/climbing-wheel.md#the-band, generated from this study's results by
# postprocess/figures/climbing_wheel.py --table.
study: climbing_band
model: climbing_wheel
description: >-
  The odd wheel from rest on the 5 deg profile at calibrated values, over the band of the
  unmeasured contact damping and friction: speed along the profile with its standard error.
parameters:
  profile_angle: 5        # deg
  profile_behind: 6.0     # m
  profile_ahead: 6.0      # m
  window: 20              # s, as configs/climbing_wheel.yaml
sweep:
  contact_damping: [1, 3, 10, 30]   # N s/m: restitution 0.95, 0.86, 0.60, 0.23
  friction: [0.5, 1, 1.5]
  kappa_a: [0.06, 0.1, 0.15]        # N m/rad
integrator:
  t_end: 30               # s
output: results/climbing_band.h5
