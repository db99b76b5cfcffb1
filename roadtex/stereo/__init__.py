"""Stereo road measurement: calibration, rectification, correlation, triangulation, registration, interpolation."""
