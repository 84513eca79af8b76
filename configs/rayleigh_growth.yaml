# Rayleigh waves of the incompressible odd half plane (paper Methods Eqs. (M62), (M63); Fig. 4e
# inset; docs/physics/continuum.md#rayleigh-waves): the surface growth q~_x = -Im k~_x against nu^o.
# Known answers (tests/studies/test_wall_impact.cpp): q~_x odd in nu^o, 0 at nu^o = 0 (job 100),
# negative for nu^o > 0 (q~_x(0.283) = -0.167): the waves grow towards -x, the side the wall's
# vibrations lean to (ell < 0) at the same nu^o.
study: rayleigh_growth
model: rayleigh_wave
description: Surface growth q~_x of the odd Rayleigh wave against the odd ratio, nu = 1.
sweep:
  nu_o: {linspace: [-1, 1, 201]}
output: results/rayleigh_growth.h5
