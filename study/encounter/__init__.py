"""One encounter: its scenario (schema and loader), intruder behaviour, the closed-loop engine, metrics, regression
gold.

Built on ``study.world``; imports nothing from ``study.mc``, ``study.cli`` or ``reports``."""
