"""Studies built from the library: calibration, droop sweeps, case studies."""
