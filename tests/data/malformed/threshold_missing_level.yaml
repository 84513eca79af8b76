# The observable criterion needs a crossing level.
study: threshold_level
model: toy
threshold:
  parameter: kappa_a
  bracket: [0, 1]
  criterion: observable
  observable: amplitude
