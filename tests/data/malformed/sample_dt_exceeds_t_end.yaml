# Observers need at least one sample step inside the run.
study: sample_dt
model: toy
integrator:
  t_end: 1.0
  sample_dt: 2.0
