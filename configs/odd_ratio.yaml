# Calibration of the odd ratio (paper S2, Fig. S3; docs/physics/odd-wall.md#odd-ratio): uniaxial
# compression of the odd wall (5 x 10 hexagons, 18 powered) by Newton force balance, against
# the drive kappa_a / kappa. Known answers, each asserted by tests/studies/test_odd_ratio.cpp:
#   nu^o odd in kappa_a / kappa, 0 for the passive wall; linear at small kappa_a / kappa with
#     slope 0.622, and over [-1, 1] the cubic nu^o = 0.621 r - 0.016 r^3 (r = kappa_a / kappa;
#     the paper's wall: 0.58 r - 0.03 r^3), rms residual 2e-4;
#   the Poisson ratio nu = 0.998 at r = 0 (stiff bars, k a^2 / kappa = 11719), even in r;
#   K^o odd (12.77 N/m at r = 0.5), E even (108 N/m at r = 0);
#   every quasistatic step ends with |force| <= 1e-10 N on every free coordinate, and the
#     paper's overdamped relaxation converges (relaxation_eigenvalue < 0) over the range.
# postprocess/figures/odd_ratio.py draws Fig. S3 B-D and fits the cubic that
# postprocess/figures/steering_nu_o.py uses to put the impacts on the nu^o axis.
study: odd_ratio
model: odd_ratio
description: >-
  S2 calibration of the odd wall: nu^o, nu, E from a compression with sliding top and bottom
  rows, K^o with clamped rows, as slopes at u_yy = 0 of cubic fits over |imposed strain| <= 1 %,
  against kappa_a / kappa in [-1, 1].
parameters:
  kappa: 48.0e-3         # N m/rad, every hinge (calibrated)
  tau_max: 12.0e-3       # N m: never reached at 1 % strain
  bond_stiffness: 1.0e5  # N/m: k a^2 / kappa = 11719, near-inextensible bars
  max_strain: 0.01       # |dy_top| / H
  steps: 5               # per side: 11 balanced states per compression
  fit_degree: 3
  force_tolerance: 1.0e-10   # N
sweep:
  kappa_ratio: {linspace: [-1, 1, 41]}   # kappa_a / kappa, step 0.05; job 20 is the passive wall
derived:
  kappa_a: "kappa_ratio * kappa"
output: results/odd_ratio.h5
