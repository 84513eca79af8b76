# A calibration data file with a problem: tests/data/calibration/unknown_column.csv.
study: calibrate_data_unknown_column
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/unknown_column.csv
