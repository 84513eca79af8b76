# The shear box with Sigma calibrated (tests/postprocess/test_rebound_box.py): p_y,out/p_y,in
# = 0.6 at kappa_a/kappa = 0.55, then the sweep at the fitted Sigma. Known answer from the
# closed form of studies/shear_box.cpp: Sigma = 0.6 / (p_y,out/p_y,in at Sigma = 1).
study: box_calibrate
model: shear_box
parameters:
  kappa: 20.0e-3
  N: 12
sweep:
  kappa_a_over_kappa: [-1.1, -0.55, 0, 0.55, 1.1]
derived:
  kappa_a: "kappa_a_over_kappa * kappa"
calibrate:
  parameters:
    Sigma: {bounds: [0.05, 1], start: 0.42}
  targets:
    - {observable: py_out_over_py_in, value: 0.6, at: {kappa_a_over_kappa: 0.55}}
  xtol_rel: 1.0e-10
  apply: true
