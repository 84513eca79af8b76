# The shear-box model of the ring's rebound (docs/physics/shear-box.md; paper Methods "Center of
# mass motion", Eq. (M20); the lines of Fig. 3f): outgoing momenta over the incoming normal
# momentum against kappa_a/kappa over the experiments' range, kappa_a in [-22e-3, 22e-3] N m/rad
# at kappa = 20e-3 N m/rad, for the ring of N = 12 and the paper's Sigma = 0.42. Known answers,
# asserted by tests/studies/test_shear_box.cpp against the closed form of studies/shear_box.cpp:
#   kappa_a = 0:  p_y,out/p_y,in = Sigma = 0.42 and p_x,out = 0;
#   p_y,out/p_y,in even and p_x,out/p_y,in odd in kappa_a, the rebound enhanced with |kappa_a|
#   (1.012 at kappa_a/kappa = +-1.1, |theta| = arctan(8 pi 1.1/12) = 1.161 rad);
#   the box leaves the floor in every job;
#   p_x,out/p_y,in has the sign of kappa_a, the lattice's (configs/rebound_momenta.yaml):
#   theta = -arctan(8 pi kappa_a/(N kappa)), the box's mode turning with the ring's wave
#   (studies/shear_box.cpp, "Handedness"); +0.5812 at kappa_a/kappa = +1.1. Near kappa_a = 0
#   it is cubic, +Sigma pi^2 theta_0^3/8, where the lattice's is linear (the lattice's comes
#   from the wall's friction, the box's from its odd stiffness alone).
# Figure: postprocess/figures/rebound_box.py results/rebound_box.h5 -o results/
study: rebound_box
model: shear_box
description: >-
  Shear-box rebound (Eq. (M20)) of the ring of 12 at the Methods' fit kappa = 20e-3 N m/rad
  and Sigma = 0.42: p_x,out/p_y,in and p_y,out/p_y,in against kappa_a/kappa.
parameters:
  kappa: 20.0e-3                       # N m/rad, the ring's hinge stiffness (Methods)
  N: 12                                # vertices of the ring
  Sigma: 0.42                          # p_y,out/p_y,in of the passive ring (Methods)
sweep:
  kappa_a_over_kappa: {linspace: [-1.1, 1.1, 45]}   # step 0.05; kappa_a from -22e-3 to 22e-3
derived:
  kappa_a: "kappa_a_over_kappa * kappa"
output: results/rebound_box.h5
