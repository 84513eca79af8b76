# The odd ratio's bulk limit, part 1 (docs/physics/odd-wall.md#bulk-limit; paper S2, Fig. S3):
# the calibration of configs/odd_ratio.yaml on self-similar walls of growing size with the same
# active pattern, rows x columns = (6 n - 1) x (12 n - 2) for n = 1..4: 5 x 10 (the steering
# wall), 11 x 22, 17 x 34, 23 x 46 hexagons. The row count stays odd and the column count
# stays 1 mod 3, so every wall has the same top row and the same mirror-invariant colour
# class powered (the small-r slope of walls of 3 to 7 rows and 6 to 13 columns moves between
# 0.50 and 0.66 with the rows and the column count mod 3). Exact tangents at rest
# (tangent_only: the slopes at u_yy = 0 that the cubic fits of configs/odd_ratio.yaml
# reproduce to 1e-2). The bulk itself is configs/odd_ratio_bulk.yaml. Known answers, asserted
# by tests/studies/test_odd_ratio.cpp and tests/postprocess/test_odd_ratio_bulk.py:
#   nu^o/r at r = kappa_a/kappa -> 0: 0.6222, 0.5930, 0.5864, 0.5835 (the bulk's 0.5765), a
#     monotonic approach, odd in r; nu 0.99817 .. 0.99801 (bulk 0.99796) and E 108.0 .. 115.6
#     N/m (bulk 118.06) approach the bulk monotonically;
#   K^o of the clamped rows is not a bulk quantity (the rows forbid the lateral expansion near
#     them, and that region scales with the wall): K^o/r of the tangents at r = 0.2 is
#     25.1 .. 28.5 N/m, between the bulk's 17.05 (no lateral strain) and 34.1 (no lateral
#     stress).
# postprocess/figures/odd_ratio_bulk.py draws the convergence with the bulk.
study: odd_ratio_sizes
model: odd_ratio
description: >-
  Exact tangents of the odd wall's S2 calibration (nu^o, nu, E with sliding rows, K^o with
  clamped rows) for self-similar walls 5 x 10 .. 23 x 46 with the same active pattern, against
  kappa_a / kappa.
parameters:
  kappa: 48.0e-3         # N m/rad, every hinge (calibrated)
  tau_max: 12.0e-3       # N m
  bond_stiffness: 1.0e5  # N/m: k a^2 / kappa = 11719
  tangent_only: 1
sweep:
  size: [1, 2, 3, 4]
  kappa_ratio: {linspace: [-1, 1, 11]}   # kappa_a / kappa, step 0.2
derived:
  rows: "6 * size - 1"
  columns: "12 * size - 2"
  kappa_a: "kappa_ratio * kappa"
output: results/odd_ratio_sizes.h5
