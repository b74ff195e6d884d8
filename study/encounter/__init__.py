"""One encounter: its scenario (``schema`` and the one builder and loader in ``scenario``), intruder behaviour, the
closed-loop ``engine``, its ``log`` record and typed ``metrics``, the paper's ``reference`` set-up, regression gold.

Built on ``study.world``; imports nothing from ``study.mc``, ``study.cli`` or ``reports``."""
