# A calibration data file with a problem: tests/data/calibration/bad_number.csv.
study: calibrate_data_bad_number
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/bad_number.csv
