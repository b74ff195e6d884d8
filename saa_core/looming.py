"""Time to contact from the growth of the intruder's image (looming), and the miss it predicts.

For an intruder of fixed physical size ``s`` at range ``r`` the angular size is ``theta = s / r`` (small angle),
so ``theta / theta_dot = r / (-r_dot) = tau``: the time to contact, independent of the unknown ``s``. The estimate
is a weighted least-squares line through ``1 / theta = r / s`` over the last ``window_s``, evaluated at the newest
sample: ``tau = (1 / theta) / (-d(1 / theta) / dt)``. Range is linear in time on a straight approach, so the line
has no lag there (a fit of ``ln theta`` would report the tau of the window's middle, 1.5 s late with a 3 s
window); the weights ``theta^4`` make it the maximum-likelihood fit for a size error of constant pixel sigma
(``var(1 / theta) ~ sigma^2 / theta^4``).

With the line-of-sight rate ``omega`` (the bearing rate not caused by own rotation, from the bearing tracker) the
same constant-velocity geometry gives the miss angle: ``|r x v| = r^2 omega`` and ``-r_dot = |v| cos phi`` make
``omega tau = tan phi``, where ``phi`` is the angle between the line of sight and the relative velocity, and the
predicted miss distance is ``d_miss = r sin phi = s sin phi / theta``. Divided by the unknown size, the *miss in
intruder sizes* ``sin(atan(omega tau)) / theta`` needs no range and no size: it is the threat measure the looming
variant acts on (``saa_core.variants``, ``docs/method-variants.md``).
"""

from __future__ import annotations

import math
from collections import deque


class LoomingEstimator:
    """Sliding-window line through ``1 / size`` against time; ``tau_s`` and ``rate_1_s`` once ``min_samples``
    sizes span at least half the window (NaN before)."""

    def __init__(self, window_s: float = 3.0, min_samples: int = 10) -> None:
        if not (math.isfinite(window_s) and window_s > 0.0):
            raise ValueError(f"window_s must be finite and positive, got {window_s!r}")
        if not (isinstance(min_samples, int) and min_samples >= 3):
            raise ValueError(f"min_samples must be an integer >= 3, got {min_samples!r}")
        self.window_s = window_s
        self.min_samples = min_samples
        self._samples: deque[tuple[float, float]] = deque()
        self.rate_1_s = math.nan  # theta_dot / theta = 1 / tau at the newest sample
        self.rate_sigma_1_s = math.nan  # its standard error from the fit's residuals
        self.size_rad = math.nan  # the fitted size at the newest sample

    def reset(self) -> None:
        self._samples.clear()
        self.rate_1_s = self.rate_sigma_1_s = self.size_rad = math.nan

    @property
    def tau_s(self) -> float:
        """Time to contact (s): inf when the image is not growing, NaN while not resolved."""
        if math.isnan(self.rate_1_s):
            return math.nan
        return 1.0 / self.rate_1_s if self.rate_1_s > 0.0 else math.inf

    def update(self, t_s: float, size_rad: float) -> None:
        """Add a measured size (NaN or <= 0: not resolved, ignored) and refit on the window ending at ``t_s``."""
        if math.isfinite(size_rad) and size_rad > 0.0:
            self._samples.append((float(t_s), 1.0 / size_rad))
        while self._samples and self._samples[0][0] < t_s - self.window_s:
            self._samples.popleft()
        self._fit()

    def _fit(self) -> None:
        n = len(self._samples)
        if n < self.min_samples or self._samples[-1][0] - self._samples[0][0] < 0.5 * self.window_s:
            self.rate_1_s = self.rate_sigma_1_s = self.size_rad = math.nan
            return
        ws = [y**-4 for _, y in self._samples]
        sw = sum(ws)
        t_bar = sum(w * t for w, (t, _) in zip(ws, self._samples, strict=True)) / sw
        y_bar = sum(w * y for w, (_, y) in zip(ws, self._samples, strict=True)) / sw
        stt = sum(w * (t - t_bar) ** 2 for w, (t, _) in zip(ws, self._samples, strict=True))
        sty = sum(w * (t - t_bar) * (y - y_bar) for w, (t, y) in zip(ws, self._samples, strict=True))
        slope = sty / stt
        resid = sum(w * (y - y_bar - slope * (t - t_bar)) ** 2 for w, (t, y) in zip(ws, self._samples, strict=True))
        y_now = y_bar + slope * (self._samples[-1][0] - t_bar)  # 1 / theta at the newest sample
        if not y_now > 0.0:  # a fit through noise that crosses zero: no usable size
            self.rate_1_s = self.rate_sigma_1_s = self.size_rad = math.nan
            return
        self.rate_1_s = -slope / y_now
        self.rate_sigma_1_s = math.sqrt(resid / (n - 2) / stt) / y_now
        self.size_rad = 1.0 / y_now


def miss_in_sizes(tau_s: float, los_rate_rad_s: float, size_rad: float) -> float:
    """Predicted miss distance in units of the intruder's own size: ``sin(atan(omega tau)) / theta``. inf when the
    intruder is not closing (tau inf), NaN when tau or the size is unknown."""
    if math.isnan(tau_s) or not (size_rad > 0.0):
        return math.nan
    if math.isinf(tau_s):
        return math.inf
    return math.sin(math.atan(abs(los_rate_rad_s) * tau_s)) / size_rad
