# A calibration data file with a problem: tests/data/calibration/no_rows.csv.
study: calibrate_data_no_rows
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/no_rows.csv
