# The odd projectile's flux against kappa_a (docs/physics/ring-and-flux.md; paper Methods "Active
# projectile", Eq. (M17), Fig. 3b-e): a ring of N = 12 with the paper's fitted values, launched, not
# rotating, at a flat wall at the two experimental speeds. Known answers, asserted by
# tests/studies/test_ring_impact.cpp and, on this whole sweep, tests/postprocess/
# test_flux_kappa_a.py:
#   Psi and p_x are odd, p_y even in kappa_a to 1e-6 (the ring and the launch are mirror
#   symmetric about the vertical through the lowest vertex, 9); Psi = 0 and p_x = 0 at
#   kappa_a = 0 (a standing wave);
#   Psi < 0 and p_x > 0 for kappa_a > 0: the amplified wave runs counter-clockwise (towards
#   increasing hinge index) and turns (S1, S2) clockwise;
#   every job rebounds (outcome 0, no self-intersection), and p_y,out/p_y,in grows with
#   |kappa_a| (0.420 -> 0.677 at 0.18 m/s, 0.388 -> 0.554 at 0.26 m/s);
#   the free ring's own threshold (growth-rate criterion of its q = 2 modes) is
#   kappa_a,c = 6.6938e-3 N m/rad, 0.758 of the continuum's 2 pi Gamma sqrt(kappa/m)/(N a) =
#   8.8307e-3 (configs/flux_theory.yaml): the curvature of the ring (3/(2 sqrt 5) = 0.671 for
#   N -> infinity) and its discreteness at N = 12.
# Performance: 82 impacts in a few seconds of CPU time (rtol 1e-9, KLU on 48 unknowns);
# figures: postprocess/figures/flux_kappa_a.py.
study: flux_kappa_a
model: ring_impact
description: >-
  Ring of 12 motorized vertices (a = 0.075 m, m = 0.2 kg, kappa = 20e-3 N m/rad,
  Gamma = 4e-3 N m s/rad, tau_max = 12e-3 N m) hitting a flat wall at 0.18 and 0.26 m/s:
  second-harmonic amplitude, phase rate and flux Psi after release, outgoing momenta, and the
  free ring's own threshold in kappa_a.
parameters:
  N: 12
  a: 0.075              # m
  vertex_mass: 0.2      # kg
  kappa: 20.0e-3        # N m/rad
  Gamma: 4.0e-3         # N m s/rad
  tau_max: 12.0e-3      # N m
  t_c: 1.0              # s
sweep:
  v0: [0.18, 0.26]                                # m/s, the two launch speeds
  kappa_a: {linspace: [-22.0e-3, 22.0e-3, 41]}    # N m/rad, step 1.1e-3; index 20 is 0
record:
  # kappa_a = -9.9e-3, 0, +9.9e-3 (the paper's Fig. 3b-d runs) at both speeds:
  # job = 41 * i_v0 + i_kappa_a
  jobs: [11, 20, 29, 52, 61, 70]
  series: [dtheta, modes, centre_of_mass]
threshold:
  parameter: kappa_a
  bracket: [1.0e-3, 22.0e-3]
  criterion: growth_rate
  xtol: 1.0e-10
output: results/flux_kappa_a.h5
