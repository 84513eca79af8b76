# A calibration data file with a problem: tests/data/calibration/sigma_negative.csv.
study: calibrate_data_sigma_negative
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/sigma_negative.csv
