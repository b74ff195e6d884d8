"""Image-level camera model: render the intruder into the sky image and detect it as CMO-HMM detectors do.

Layers: ``scene`` (sky, target, blur, haze, noise) < ``cmo`` (morphological pre-filter) < ``hmm`` (temporal filter
bank) < ``detector`` (full frame or window) < ``approach`` (synthetic calibration runs) and ``in_loop`` (the image
pipeline as the encounter's camera). See ``docs/sensor.md``.
"""
