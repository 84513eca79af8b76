# The growth-rate criterion crosses zero: it takes no observable.
study: threshold_growth_rate
model: toy
threshold:
  parameter: kappa_a
  bracket: [0, 1]
  observable: amplitude
