# A long run at the model's sample_dt (0.05 s): 2 x 10^7 samples.
study: t_end_long
model: toy
integrator:
  t_end: 1.0e+6
