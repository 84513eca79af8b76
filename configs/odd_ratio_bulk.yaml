# The odd ratio's bulk limit, part 2 (docs/physics/odd-wall.md#bulk-limit; paper S2, Fig. S3):
# the honeycomb with the wall's active pattern (one hexagon in three powered, the 3-colouring) as a
# periodic cell of three hexagons under imposed macroscopic strain (studies/odd_ratio.cpp,
# "The bulk"), against kappa_a / kappa: nu^o, nu, E under uniaxial stress along y (the sliding
# wall's test in the bulk), K^o, and the isotropic moduli B, mu, K^o. Known answers, asserted
# by tests/studies/test_odd_ratio.cpp:
#   B = k / (2 sqrt 3) = 28867.5 N/m for every kappa_a (a dilation bends no hinge: closed form);
#   the response is isotropic to rounding (the cell's three-fold symmetry); K_o = K^o exactly;
#   nu^o = 0.57647 r - 0.0003 r^3 (r = kappa_a / kappa, cubic fit over [-1, 1]): the paper's
#     0.58 r - 0.03 r^3: the slope 0.61 % below; K^o = 17.049 r N/m exactly linear;
#   the passive bulk: nu^o = K^o = 0, nu = 0.99796, E = 118.06 N/m, mu = 29.545 N/m;
#   the self-similar walls of configs/odd_ratio_sizes.yaml approach these values.
study: odd_ratio_bulk
model: odd_ratio_bulk
description: >-
  Bulk limit of the odd wall's S2 calibration: a periodic cell of the powered honeycomb under
  imposed macroscopic strain; nu^o, nu, E, K^o and the moduli B, mu, K^o against kappa_a/kappa.
parameters:
  kappa: 48.0e-3         # N m/rad, every hinge
  bond_stiffness: 1.0e5  # N/m, as the walls
sweep:
  kappa_ratio: {linspace: [-1, 1, 41]}   # kappa_a / kappa, step 0.05; job 20 is passive
derived:
  kappa_a: "kappa_ratio * kappa"
output: results/odd_ratio_bulk.h5
