"""The encounter's camera by name: the statistical detector (``study.world.sensing.sensor``, what the Monte Carlo flies)
or the image pipeline in the loop (``study.world.sensing.imaging.in_loop``). Kept apart from both so neither imports the
other: the image pipeline builds on the statistical sensor's types, not the reverse."""

from __future__ import annotations

import numpy as np

from study.world.sensing.imaging.in_loop import ImageCameraSensor
from study.world.sensing.sensor import CameraSensor
from study.world.sensing.sensor_params import SensorParams


def make_sensor(params: SensorParams, rng: np.random.Generator) -> CameraSensor:
    """``pipeline = "image"``: the image pipeline in the loop; otherwise the statistical detector."""
    if params.pipeline == "image":
        return ImageCameraSensor(params, rng)
    return CameraSensor(params, rng)
