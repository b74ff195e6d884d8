"""The world an encounter is flown in: aircraft (JSBSim and the kinematic reference), autopilot, guidance, camera
sensor, geodesy.

Imports nothing from ``study.encounter``, ``study.mc``, ``study.cli`` or ``reports``."""
