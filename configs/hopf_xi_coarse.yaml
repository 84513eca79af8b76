# hopf_xi at half its resolution (every other point of xi), the earlier file that
# `oddsweep run configs/hopf_xi.yaml --reuse coarse.h5` extends to the full study, computing
# only the 200 new jobs (configs/README.md, "Growing a study without recomputing"). Known
# answer, asserted by tests/engine/test_reuse.cpp: the extension equals a fresh run of
# hopf_xi value by value (determinism: a job is a function of its key alone); its physics is
# hopf_xi's (docs/physics/odd-block.md).
study: hopf_xi_coarse
model: odd_block
description: >-
  Odd block at the calibrated hardware values (Methods S2): amplitude, frequency and sense of
  the late-time motion against the drive ratio xi = kappa_a/Gamma*sqrt(I/kappa), and the
  linear threshold in xi.
parameters:
  kappa: 48.0e-3                 # N m/rad, rubber-band hinge stiffness
  tau_max: 12.0e-3               # N m, motor saturation torque
  I: 1.125e-3                    # kg m^2 = m a^2, m = 0.2 kg, a = 0.075 m
  Gamma: 2.8263343185959745e-3   # N m s/rad = sqrt(I kappa)/Q with Q = 2.6
  z0: 0.05                       # rad: a small kick from rest, along dtheta1
sweep:
  xi: {linspace: [0, 2, 201]}    # step 0.01: xi = job / 100, every other point of hopf_xi
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
record:
  jobs: [80, 120]                # xi = 0.8 and 1.2, as hopf_xi's jobs 160 and 240
  series: [z, dz_dt]
threshold:
  parameter: xi
  bracket: [0.5, 1.5]
  scan_points: 20                # spacing 1/19: no scan point falls on xi = 1 itself
  criterion: growth_rate
  xtol: 1.0e-10
output: results/hopf_xi_coarse.h5
