# The climbing odd wheel from rest (paper Fig. 2d-e, Methods "Experimental setup";
# docs/physics/climbing-wheel.md): the hexagon of six motorized vertices, each a 50 mm disc
# fixed to one of its arms, on the air table tilted by 6 deg (g_eff = 1 m/s^2 along -y),
# pressed on a straight profile rotated by profile_angle, with the regularised Coulomb
# friction of the profile's silicone strips. Calibrated values only: the model's default
# damping (Q = 2.6 of the free block's symmetric mode, Gamma = 2.644e-3 N m s/rad), kappa and
# tau_max of the hardware; the unmeasured contact damping and friction at their defaults
# (c_c = 10 N s/m, mu = 1; their band: configs/climbing_band.yaml). Speed along the profile
# and altitude rate, each with its batch-means standard error over a 20 s window, against
# kappa_a and the angle; the kappa_a above which the wheel, started at rest on its face,
# climbs (speed > 5 mm/s). The paper gives no kappa_a for the wheel.
# Known answers, each asserted by tests/studies/test_climbing_wheel.cpp:
#   kappa_a = 0 and 0.04 (below the loaded wheel's cycle): the wheel rests, creeping down at
#     |speed| < 1 mm/s; 0 deg: kappa_a -> -kappa_a mirrors the speed;
#   the wheel travels to the right (speed > 0 at 0 deg) for kappa_a > 0, where (S1, S2)
#     turns clockwise (rotation_sense -1) and the hexagon rolls clockwise (roll_rate < 0);
#   the onset from rest and the speeds of docs/physics/climbing-wheel.md#results (generated
#     from this study's results by postprocess/figures/climbing_wheel.py --table; checked by
#     tests/postprocess/test_climbing_wheel.py).
study: climbing_wheel
model: climbing_wheel
description: >-
  The odd wheel on a tilted air table, started at rest on its face on a profile with friction,
  at calibrated values: speed along the profile and altitude rate (with standard errors),
  cycle sense and energy terms against kappa_a and the profile angle; the kappa_a above which
  it climbs (speed > 5 mm/s) at each angle.
parameters:
  profile_behind: 6.0     # m: room for the downhill runs (30 s at <= 0.2 m/s)
  profile_ahead: 6.0      # m
  window: 20              # s: 5 batches of 4 s (about three faces at 60 mm/s) for the errors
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
  bracket: [0.04, 0.12]
  criterion: observable
  observable: speed
  level: 0.005            # m/s: "climbs" = progresses uphill by more than 5 mm/s
  xtol: 2.0e-3
  scan_points: 5
  max_evaluations: 12
output: results/climbing_wheel.h5
