# A calibration data file with a problem: tests/data/calibration/field_count.csv.
study: calibrate_data_field_count
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/field_count.csv
