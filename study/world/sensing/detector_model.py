"""The statistical detector a profile describes (``docs/sensor.md``): what the CMO-HMM pipeline shows, per frame.

State carried from frame to frame (scalar code: it runs in every Monte Carlo frame):

- Detection of a visible target is a two-state Markov chain whose stationary probability is the profile's
  ``p = P(detect | x)`` (``x`` the contrast-weighted angular size in px, class and background from the profile):
  ``P(detect | detected before) = p + rho (1 - p)``, ``P(detect | missed before) = p (1 - rho)``; ``rho`` is the
  lag-1 correlation of the detection indicator (the profile's ``[persistence]`` for the background). The stationary
  rate is ``p`` exactly.
- Acquisition: the temporal filter reports nothing during the first ``acquisition_frames`` frames of a target in view.
- False tracks: onsets at ``false_tracks_per_hour`` (Poisson, at most one alive), exponential durations of mean
  ``false_track_mean_duration_s``, a uniform start in the image and a constant image velocity, Gaussian per axis of
  sigma ``false_track_speed_px_s``; a track leaving the image ends.
- Bursty dropouts (Gilbert-Elliott): bursts start at ``dropout_burst_rate_hz`` and last an exponential time of mean
  ``dropout_burst_mean_s``; nothing is reported during a burst.

Every frame draws the same block (8 uniforms, 4 normals) whatever happens, for common random numbers.
"""

from __future__ import annotations

import math

from study.world.sensing.sensor_profile import KOSCHMIEDER, SensorProfile


class ProfileDetector:
    N_UNIFORM = 8
    N_NORMAL = 4

    def __init__(
        self,
        profile: SensorProfile,
        background: str,
        frame_period_s: float,
        width_px: float,
        height_px: float,
        fx_px: float,
    ) -> None:
        self.profile = profile
        self.background = background
        self.fx_px = fx_px
        self.width_px, self.height_px = width_px, height_px
        dt = frame_period_s
        self.rho = profile.persistence_for(background)
        self.acquisition_frames = profile.acquisition_frames
        self.q_false_onset = 1.0 - math.exp(-profile.false_tracks_per_hour[background] * dt / 3600.0)
        self.q_false_end = 1.0 - math.exp(-dt / profile.false_track_mean_duration_s)
        self.q_burst_start = 1.0 - math.exp(-profile.dropout_burst_rate_hz * dt)
        self.q_burst_end = 1.0 - math.exp(-dt / profile.dropout_burst_mean_s)
        self.dt = dt
        self._cls = None
        self._cls_span = math.nan
        # the class's terms of SensorProfile.signal / probability, for the inlined per-frame forms (same operations)
        self._cls_terms = (math.nan,) * 5
        self._extinction = -KOSCHMIEDER
        self._visibility_m = profile.visibility_m
        self.detected = False  # the chain's state (last frame)
        self.frames_in_view = 0
        self.false_uv: list[float] | None = None  # alive false track: [u, v, du_dt, dv_dt]
        self.in_burst = False
        self.p_last = math.nan  # the last visible frame's P(detect | x), before persistence

    def _set_class(self, span_m: float) -> None:
        cls = self._cls = self.profile.class_for_span(span_m)
        self._cls_span = span_m
        self._cls_terms = (
            cls.height_m,
            cls.span_m,
            abs(cls.contrast),
            math.log(cls.p50[self.background]),
            cls.scale[self.background],
        )

    def step(self, draws, normals, visible: bool, span_m: float, range_m: float):
        """Advance one frame. Returns (true target reported?, false track pixel or None, dropped?)."""
        # Dropout bursts.
        if self.in_burst:
            self.in_burst = draws[7] >= self.q_burst_end
        else:
            self.in_burst = draws[7] < self.q_burst_start
        # The target: Markov chain on the profile's stationary probability.
        if visible:
            if span_m != self._cls_span:
                self._set_class(span_m)
            # x = profile.signal(cls, span_m, range_m, fx_px), p = profile.probability(cls, background, x); inlined
            height_m, cls_span_m, contrast, log_p50, scale = self._cls_terms
            size = span_m / range_m * self.fx_px
            height = size * height_m / cls_span_m
            x = size * height * contrast * math.exp(self._extinction * range_m / self._visibility_m)
            if x <= 0.0:
                p = 0.0
            else:
                z = (math.log(x) - log_p50) / scale
                p = 1.0 / (1.0 + math.exp(-z)) if z >= 0.0 else math.exp(z) / (1.0 + math.exp(z))
            self.p_last = p
            p_now = p + self.rho * (1.0 - p) if self.detected else p * (1.0 - self.rho)
            self.detected = draws[0] < p_now
            self.frames_in_view += 1
        else:
            self.detected = False
            self.frames_in_view = 0
        true_reported = self.detected and self.frames_in_view > self.acquisition_frames
        # False tracks.
        f = self.false_uv
        if f is not None:
            f[0] += f[2] * self.dt
            f[1] += f[3] * self.dt
            if draws[6] < self.q_false_end or not (0.0 <= f[0] <= self.width_px and 0.0 <= f[1] <= self.height_px):
                self.false_uv = f = None
        elif draws[2] < self.q_false_onset:
            sigma = self.profile.false_track_speed_px_s
            self.false_uv = f = [
                draws[4] * self.width_px,
                draws[5] * self.height_px,
                sigma * normals[2],
                sigma * normals[3],
            ]
        return true_reported, (None if f is None else (f[0], f[1])), self.in_burst
