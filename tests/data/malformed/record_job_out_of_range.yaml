# The product sweep has 2 x 3 = 6 jobs, numbered 0 to 5.
study: record_range
model: toy
sweep:
  kappa: [1, 2]
  Gamma: [0.1, 0.2, 0.3]
record:
  jobs: [0, 5, 6]
