# A bracket is [lower, upper].
study: threshold_bracket
model: toy
threshold:
  parameter: kappa
  bracket: [2, 0.5]
