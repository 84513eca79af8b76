# A data row is one run: the file has a column for every swept axis.
study: calibrate_data_missing_axis
model: toy
sweep:
  Gamma: [0.1, 0.2]
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/missing_axis.csv
