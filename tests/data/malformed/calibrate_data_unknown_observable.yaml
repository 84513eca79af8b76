# A calibration data file with a problem: tests/data/calibration/unknown_observable.csv.
study: calibrate_data_unknown_observable
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  data: ../calibration/unknown_observable.csv
