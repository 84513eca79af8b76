# The odd block's Hopf bifurcation in the drive ratio xi (docs/physics/odd-block.md;
# paper Fig. 1i-j, Eqs. (2), (3)). Known answers, each asserted by
# tests/studies/test_odd_block.cpp:
#   threshold xi_c = 1 (a complex pair crosses at omega_0 = sqrt(kappa/I) = 6.532 rad/s);
#   |xi| >= 1.1: a limit cycle of radius z_lim = tau_max/Gamma*sqrt(I/kappa) = 0.65 rad at
#                omega_0, counter-clockwise for kappa_a > 0;
#   |xi| <= 0.9: back to rest, at the rate Re s_+ of the leading linear mode.
study: hopf_xi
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
  xi: {linspace: [0, 2, 401]}    # step 0.005: xi = job / 200
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
record:
  jobs: [160, 240]               # xi = 0.8 (decays) and xi = 1.2 (limit cycle)
  series: [z, dz_dt]
threshold:
  parameter: xi
  bracket: [0.5, 1.5]
  scan_points: 20                # spacing 1/19: no scan point falls on xi = 1 itself
  criterion: growth_rate
  xtol: 1.0e-10
output: results/hopf_xi.h5
