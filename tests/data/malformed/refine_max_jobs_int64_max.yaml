study: max_jobs_2_63
model: toy
sweep:
  kappa: [1, 2, 3]
refine:
  observable: amplitude
  depth: 2
  max_jobs: 9223372036854775807
