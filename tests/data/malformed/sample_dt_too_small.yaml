# A sample_dt in the wrong unit: 10^300 samples, which no observer can keep.
study: sample_dt_tiny
model: toy
integrator:
  t_end: 1.0
  sample_dt: 1.0e-300
