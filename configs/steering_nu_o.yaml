# A passive projectile against the odd wall (paper Fig. 4, Extended Data Fig. 3;
# docs/physics/odd-wall.md#impact): an 8.2 kg disc (radius 0.15 m) at 0.5 m/s straight down on the
# wall's centre, contact with friction (mu = 0.5), over the experiments' kappa_a range. Known
# answers, each asserted by tests/studies/test_wall_impact.cpp:
#   alpha, spin, ell, the S1-S2 loop area odd in kappa_a (jobs j and 20 - j mirror images to
#     1e-6 relative), all 0 at kappa_a = 0 (job 10) to 1e-9;
#   kappa_a = +22e-3 (job 20, nu^o = +0.283): alpha = -0.0406 rad (steered towards -x, the sign
#     of the point-force slope of Eq. (5)), ell = -0.0567 m (the left edge vibrates more, as in
#     the paper's Fig. 4c, and as Rayleigh waves grow: q~_x(0.283) < 0), spin +0.173 rad/s;
#   restitution 0.62, contact 1.24 s, bars stretched by at most 0.3 %.
# Recorded for Fig. 4b-d: kappa_a = -22e-3, 0, +22e-3. postprocess/figures/steering_nu_o.py
# draws Fig. 4b-g, with nu^o from the calibration of this same 5 x 10 wall (results/
# odd_ratio.h5; the script refuses a calibration of another wall: nu^o depends on the wall's
# size, configs/odd_ratio_sizes.yaml, whose bulk slope is 0.5765 against this wall's 0.6208).
study: steering_nu_o
model: wall_impact
description: >-
  Passive 8.2 kg disc at 0.5 m/s against the odd wall (5 x 10 hexagons, 18 powered): outgoing
  angle alpha, spin, centre of vibration ell over 2 s from the first contact, S1-S2 loop,
  against kappa_a in [-22e-3, 22e-3] N m/rad.
parameters:
  kappa: 48.0e-3            # N m/rad, every hinge
  tau_max: 12.0e-3          # N m
  bond_stiffness: 1.0e5     # N/m
  projectile_mass: 8.2      # kg
  projectile_radius: 0.15   # m
  projectile_speed: 0.5     # m/s
  friction: 0.5
  window: 2.0               # s after the first contact
sweep:
  kappa_a: {linspace: [-22.0e-3, 22.0e-3, 21]}   # N m/rad, step 2.2e-3; job 10: kappa_a = 0
record:
  jobs: [0, 10, 20]
output: results/steering_nu_o.h5
