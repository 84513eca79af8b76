study: record_huge
model: toy
sweep:
  kappa: [1, 2]
record:
  jobs: [0, 99999999999999999999]
