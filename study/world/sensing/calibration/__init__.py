"""Offline calibration tools: fit the statistical detector to the image pipeline (``calibrate``, ``sensor_fit``) and
count false tracks on target-free sky (``false_track_count``). Never imported by a flight."""
