# The odd wheel over a bumpy terrain (paper Extended Data "Locomotion over complex terrain";
# docs/physics/climbing-wheel.md#terrain): the climbing wheel of configs/climbing_wheel.yaml
# (calibrated values) on the paper's profile inclined by 5 deg, carrying sin^2 bumps of 1 cm
# every 30 cm from 25 cm ahead of the start. The recorded centre-of-mass trajectory, coloured
# by the phase of the S1-S2 cycle, is the figure. Known answers
# (tests/studies/test_climbing_wheel.cpp): at the default contact damping the wheel does not
# climb the 5 deg profile (docs/physics/climbing-wheel.md#results) and does not reach the
# first crest (0.40 m along the incline): cycling clockwise (kappa_a > 0) it slides back down
# the incline, and the energy balance closes over the whole run.
study: climbing_terrain
model: climbing_wheel
description: >-
  The odd wheel crossing a bumpy profile: trajectory of the centre of mass and phase of the
  S1-S2 cycle.
parameters:
  kappa_a: 0.1            # N m/rad: above the onset from rest on the level and at 2.5 deg
  profile_angle: 5        # deg: the paper's
  profile_behind: 4.0     # m: room for rolling back
  profile_ahead: 2.5      # m
  terrain_height: 0.01    # m
  terrain_wavelength: 0.3 # m
  terrain_start: 0.25     # m
  window: 18              # s: the energy terms over the whole run
integrator:
  t_end: 18              # s
record:
  jobs: [0]
  series: [centre, shear, phase, orientation]
output: results/climbing_terrain.h5
