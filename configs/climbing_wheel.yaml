# The climbing odd wheel (paper Fig. 2d-e, Methods "Experimental setup";
# docs/physics/climbing-wheel.md): the hexagon of six motorized vertices on the air table
# tilted by 6 deg (g_eff = 1 m/s^2 along -y), pressed on a straight profile rotated by
# profile_angle, with the regularised Coulomb friction of the profile's silicone strips
# (mu = 1). Speed along the profile and altitude gained per second against kappa_a (both
# signs) and the profile's angle; the kappa_a above which the wheel climbs at each angle.
# Hinge damping: Q = 3.5, the hexagon_cycle study's low-damping point, whose free-wheel Hopf
# threshold (17.35e-3 N m/rad) lies below the 22e-3 at which the experiments cycle and climb;
# with the linkage's Q = 2.6 (threshold 23.35e-3) the model wheel climbs 3 deg but not 5 deg
# at any kappa_a (the saturated motors cap the drive; docs/physics/climbing-wheel.md).
# Known answers, each asserted by tests/studies/test_climbing_wheel.cpp:
#   kappa_a = 0 (and any kappa_a below the loaded wheel's cycle): the wheel creeps down, in
#     steady sliding at v_s atanh(tan alpha / mu) = -8.77e-5 m/s at 5 deg (the regularised
#     friction; reached after ~30 s, the 10 s runs here are still settling), 0 at 0 deg;
#   the mirror image: (kappa_a, alpha) -> (-kappa_a, -alpha) reverses the speed;
#   the wheel travels to the right (speed > 0 at 0 deg) for kappa_a > 0, where (S1, S2)
#     turns clockwise (rotation_sense -1) and the hexagon rolls clockwise (roll_rate < 0):
#     the direction of travel is fixed by the sense of the cycle;
#   at 5 deg it climbs for kappa_a >= 0.05 (48 mm/s at 0.06; threshold 0.0485, final bracket
#     [0.048, 0.0485] N m/rad), and the energy balance closes: motor work = dissipation +
#     potential gained + kinetic and elastic change.
study: climbing_wheel
model: climbing_wheel
description: >-
  The odd wheel on a tilted air table, pressed by g_eff = 1 m/s^2 on a profile with friction:
  speed along the profile, altitude rate, cycle sense and energy terms against kappa_a and the
  profile angle; the kappa_a above which it climbs (speed > 5 mm/s) at each angle.
parameters:
  profile_behind: 4.0     # m: room for the downhill runs (10 s at <= 0.3 m/s)
  profile_ahead: 2.0      # m
constants:
  Q: 3.5                  # quality factor of the hinge damping (header)
sweep:
  profile_angle: [0, 2.5, 5, 7.5]                      # deg
  kappa_a: [-0.06, -0.05, -0.04, 0, 0.04, 0.05, 0.06]  # N m/rad
derived:
  Gamma: "sqrt(vertex_mass * a^2 * kappa) / Q"                   # N m s/rad
integrator:
  t_end: 10               # s: the cycle grows and the wheel settles (~3 s), 5 s window
record:
  jobs: [14, 20]          # 5 deg, kappa_a = -0.06 (rolls down) and +0.06 (climbs)
  series: [centre, shear, phase, orientation]
threshold:
  parameter: kappa_a
  bracket: [0.03, 0.07]
  criterion: observable
  observable: speed
  level: 0.005            # m/s: "climbs" = progresses uphill by more than 5 mm/s
  xtol: 1.0e-3
  scan_points: 5
  max_evaluations: 12
output: results/climbing_wheel.h5
