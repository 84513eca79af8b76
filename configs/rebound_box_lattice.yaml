# The shear-box model (configs/rebound_box.yaml) with Sigma fitted to the lattice's own passive
# rebound (configs/rebound_momenta.yaml at kappa_a = 0, both launch speeds): the box lines of
# Fig. 3f that share the lattice's inelastic loss, so that the comparison tests the shape of
# the kappa_a dependence, not the offset. The targets come from the lattice's results file:
#   /usr/bin/python3 postprocess/calibration_targets.py results/rebound_momenta.h5 \
#       --observable py_out_over_py_in --at kappa_a_over_kappa=0 \
#       -o results/rebound_lattice_targets.csv
# (scripts/demo runs this chain from the repository root; the data path below is relative to
# this file's folder). The two rows (0.18 and 0.26 m/s) share the box's kappa_a/kappa = 0; the
# box's p_y,out/p_y,in is Sigma exactly there, so the least-squares Sigma is their mean.
# Known answer, asserted by tests/postprocess/test_rebound_momenta.py: Sigma = the mean of the
# lattice's two passive rebounds to 1e-8, and the sweep = configs/rebound_box.yaml scaled by
# Sigma / 0.42 (the box is linear: both ratios are proportional to Sigma).
study: rebound_box_lattice
model: shear_box
description: >-
  Shear-box rebound (the Methods' centre-of-mass model) of the ring of 12 with Sigma fitted to the lattice's
  passive rebound: p_x,out/p_y,in and p_y,out/p_y,in against kappa_a/kappa.
parameters:
  kappa: 20.0e-3                       # N m/rad, the ring's hinge stiffness (Methods)
  N: 12                                # vertices of the ring
  Sigma: 0.42                          # the start of the fit (the paper's value)
sweep:
  kappa_a_over_kappa: {linspace: [-1.1, 1.1, 45]}   # step 0.05; kappa_a from -22e-3 to 22e-3
derived:
  kappa_a: "kappa_a_over_kappa * kappa"
calibrate:
  parameters:
    Sigma: {bounds: [0.05, 1.0]}
  data: ../results/rebound_lattice_targets.csv
  xtol_rel: 1.0e-10
  apply: true
output: results/rebound_box_lattice.h5
