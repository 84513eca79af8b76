# The climbing odd wheel's gait where no rolling orbit converges: its largest Lyapunov
# exponent, return map and mean speed with a 95% interval from one long run per angle
# (docs/physics/climbing-wheel.md#the-rolling-orbit; engine/orbit/lyapunov.hpp). Calibrated
# values (Q = 2.6, c_c = 10 N s/m, mu = 1, discs on their arms: the model's defaults),
# kappa_a = 0.06 N m/rad, the rolling start of configs/climbing_wheel_orbit.yaml (a rigid roll
# uphill at 0.12 m/s). The tangent vector is carried with the model's Jacobian and renormalised
# every 0.5 s; the time shift and the translation along the incline, whose exponents are 0,
# are projected out, so the exponent is the largest nontrivial one. The return map is the
# crossings of S2 falling through 0 (the shear cycle turns clockwise for kappa_a > 0); the speed
# is the drift along the symmetry `along` (the centre of mass's progress along the incline).
# Known answers (tests/studies/test_climbing_lyapunov.cpp, on a shortened run): at 0 deg, on
# the stable rolling orbit, the exponent equals ln |mu| / T of the orbit's largest nontrivial
# Floquet multiplier (0.603 per T = 0.7643 s: -0.662 1/s) within its error, the speed the
# orbit's s / T = 119.36 mm/s within its interval, and the return map a finite set (4
# crossings per 3 faces). postprocess/figures/return_map.py draws the return maps of a run
# (T[n + 1] against T[n], the advance per return d[n + 1] against d[n]); a run costs at most
# 112 s of CPU per angle, 19 s at 7.5 deg (CVODES with one sensitivity column at rtol 1e-8).
study: climbing_wheel_lyapunov
model: climbing_wheel
description: >-
  The odd wheel rolling on a straight incline at calibrated values, kappa_a = 0.06: the
  largest nontrivial Lyapunov exponent, the return map of the shear cycle's section and the
  mean speed with its 95% interval from a 300 s run at each of four profile angles.
parameters:
  profile_behind: 50.0    # m: room for 320 s at <= 0.15 m/s either way
  profile_ahead: 50.0     # m
  start_speed: 0.12       # m/s uphill: the rolling start of climbing_rolling.yaml
  kappa_a: 0.06           # N m/rad
  window: 5               # s: the sweep's own short runs (t_end below) only
sweep:
  profile_angle: [0, 2.5, 5, 7.5]                          # deg
integrator:
  t_end: 5                # s: the sweep's jobs are not the result here
lyapunov:
  transient: 20           # s: the rolling start settles onto the gait
  duration: 300           # s: 15 batches of 20 s (about 26 faces each)
  renormalise: 0.5        # s
  batches: 15
  project: [time, along]  # the zero exponents of the time shift and the translation
  rate: along             # the speed along the incline
  section: {series: shear, column: S2, level: 0, direction: -1}
  rtol: 1.0e-8            # as the orbit's (configs/climbing_wheel_orbit.yaml)
  atol: 1.0e-11
output: results/climbing_wheel_lyapunov.h5
