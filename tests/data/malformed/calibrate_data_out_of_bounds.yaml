# A calibration data file with a problem: tests/data/calibration/out_of_bounds.csv.
study: calibrate_data_out_of_bounds
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/out_of_bounds.csv
