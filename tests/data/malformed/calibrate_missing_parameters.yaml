# A calibration needs the symbols it fits.
study: calibrate_parameters
model: toy
calibrate:
  targets: [{observable: amplitude, value: 0.1}]
