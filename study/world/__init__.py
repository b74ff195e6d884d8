"""The world an encounter is flown in, in two rooms: ``flight`` (JSBSim aircraft, the kinematic reference,
autopilot, guidance, geodesy, track follower) and ``sensing`` (camera, lens, detector model, sensor profiles,
imaging, and the offline calibration tools in ``sensing.calibration``).

Imports nothing from ``study.encounter``, ``study.mc``, ``study.cli`` or ``reports`` (checked by
``tests/test_layers.py``)."""
