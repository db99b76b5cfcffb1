"""Stereo road measurement: calibration, rectification, correlation, triangulation, registration, interpolation."""

import cv2

# OpenCV sums its parallel reductions (the Jacobians of calibrateCamera and stereoCalibrate,
# among others) in the order its worker threads finish, so their last digits change with the
# machine's load: the same images calibrated with snakemake -j1 and -j2 gave focal lengths
# 1e-11 apart, which then moved every road height and every table after it. One OpenCV thread
# keeps the stage deterministic; the study runs its jobs side by side instead.
cv2.setNumThreads(1)
