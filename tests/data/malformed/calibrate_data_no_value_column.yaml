# A calibration data file with a problem: tests/data/calibration/no_value_column.csv.
study: calibrate_data_no_value_column
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/no_value_column.csv
