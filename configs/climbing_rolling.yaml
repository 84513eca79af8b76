# The climbing odd wheel started rolling (docs/physics/climbing-wheel.md#results): the
# study of configs/climbing_wheel.yaml (calibrated values, the same sweep and window) with the
# hexagon started in a rigid roll uphill at 0.12 m/s (about its rolling speed on the level)
# about the line under its bottom face. Where the rolling branch exists it is kept down to a
# kappa_a below the onset from rest: the threshold search's scan (every point started from
# the same rolling state) locates the least kappa_a that sustains climbing once rolling.
# Known answers (tests/studies/test_climbing_wheel.cpp, tests/postprocess/
# test_climbing_wheel.py): the sustained limit and the speeds of
# docs/physics/climbing-wheel.md#results, generated from this study's results by
# postprocess/figures/climbing_wheel.py --table.
study: climbing_rolling
model: climbing_wheel
description: >-
  The odd wheel on a tilted air table, started rolling uphill at 0.12 m/s on a profile with
  friction, at calibrated values: speed along the profile and altitude rate (with standard errors),
  cycle sense and energy terms against kappa_a and the profile angle; the kappa_a above which
  rolling it keeps climbing (speed > 5 mm/s) at each angle.
parameters:
  profile_behind: 6.0     # m: room for the downhill runs (30 s at <= 0.2 m/s)
  profile_ahead: 6.0      # m
  window: 20              # s: 5 batches of 4 s (about three faces at 60 mm/s) for the errors
  start_speed: 0.12       # m/s uphill: a rigid roll about the bottom face's contact line
sweep:
  profile_angle: [0, 2.5, 5, 7.5]                          # deg
  kappa_a: [-0.1, 0, 0.04, 0.06, 0.08, 0.1, 0.12]          # N m/rad
integrator:
  t_end: 30               # s: the cycle grows and the wheel settles, then the 20 s window
record:
  jobs: [12, 19]          # 2.5 and 5 deg at kappa_a = 0.1
  series: [centre, shear, phase, orientation]
threshold:
  parameter: kappa_a
  bracket: [0.01, 0.12]
  criterion: observable
  observable: speed
  level: 0.005            # m/s: "climbs" = progresses uphill by more than 5 mm/s
  xtol: 2.0e-3
  scan_points: 5
  max_evaluations: 12
output: results/climbing_rolling.h5
