"""Sensing: the simulated camera (statistical detector, lens, parameters), the named sensor profiles with their
TOML files (``profiles/``), the image-level pipeline (``imaging``) and the offline calibration tools
(``calibration``)."""
