# A recorded job at record_dt 1e-12: 10^12 rows of its series.
study: record_dt_tiny
model: toy
integrator:
  t_end: 1.0
  record_dt: 1.0e-12
record:
  jobs: [0]
