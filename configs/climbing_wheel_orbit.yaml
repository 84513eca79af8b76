# The climbing odd wheel's rolling gait as a relative periodic orbit
# (docs/physics/climbing-wheel.md#the-rolling-orbit): on the straight incline a wheel that
# rolls one face returns to itself relabelled by one vertex (the model's discrete symmetry,
# `rolls`) and moved along the profile (the symmetry `along`), so the solver closes
# x(T) = g_along(s) G x(0) and the speed on the orbit is exactly s / T. Calibrated values
# (Q = 2.6, the model's defaults, discs on their arms) with the start of
# configs/climbing_rolling.yaml (a rigid roll uphill at 0.12 m/s), kappa_a = 0.06 at each
# angle: the transient's closest relative return seeds the orbit, and the rolling branch is
# followed in kappa_a downwards from it (at most 80 points). Only the level has a rolling orbit
# at 0.06; its branch (at most 255 s of CPU) stays stable down to the fast gait's fold, located
# at kappa_a = 0.02295, and its points run out on the unstable side.
# The fold in the docs' table, the least kappa_a that sustains the roll (0.01955), is on no
# branch from 0.06 but on the slow gait's, which climbing_orbit.py follows from 0.0205
# through it and back along its unstable side.
# Known answers (tests/studies/test_climbing_orbit.cpp): at 0 deg the orbit's speed s / T lies
# within the standard error of a long transient's speed, the mirror image
# (kappa_a, disc_arm) -> (-kappa_a, -disc_arm) rolls the other way (rolls: -1) at the same
# speed, the same period and multipliers; the per-angle table (this study cut per angle, other
# seeds and roll counts where one face does not close, k = 0 for a gait that does not roll,
# the level's branches from 0.0205, 0.025 and 0.06) is written by postprocess/figures/climbing_orbit.py
# --run and checked by tests/postprocess/test_climbing_orbit.py.
study: climbing_wheel_orbit
model: climbing_wheel
description: >-
  The odd wheel rolling on a straight incline at calibrated values: its rolling gait as a
  relative periodic orbit (one face per period), the exact speed s / T, Floquet stability, and
  the rolling branch against kappa_a with its fold, at four profile angles.
parameters:
  profile_behind: 6.0     # m: room for the transients (20 s at <= 0.2 m/s), as climbing_rolling
  profile_ahead: 6.0      # m
  start_speed: 0.12       # m/s uphill: the rolling start of climbing_rolling.yaml
  kappa_a: 0.06           # N m/rad: where each branch starts
sweep:
  profile_angle: [0, 2.5, 5, 7.5]                          # deg
integrator:
  t_end: 10               # s: the observables on the orbit over its periodic continuation
orbit:
  transient: 10           # s: the rolling start settles onto the gait
  max_period: 2           # s: one face at >= 40 mm/s
  symmetries: [along]
  rolls: 1                # one face per period (the wheel rolls right for kappa_a > 0)
  rtol: 1.0e-8
  atol: 1.0e-11
  tolerance: 1.0e-8
  max_iterations: 15      # a good seed converges in 4; a gait that is no such orbit stops here
  continuation:
    parameter: kappa_a
    start_step: -2.0e-3   # from the job's orbit downwards: the fold is below
    bounds: [0.005, 0.12]
    step: 1.0e-2          # the largest step: the orbit's state changes fast against kappa_a
    max_points: 80        # from 0.06 the fold lies many points down
output: results/climbing_wheel_orbit.h5
