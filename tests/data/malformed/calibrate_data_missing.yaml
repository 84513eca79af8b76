# The data file does not exist.
study: calibrate_data_missing
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/no_such_targets.csv
