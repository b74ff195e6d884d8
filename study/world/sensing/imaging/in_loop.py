"""The image pipeline as the encounter's camera: every frame is rendered and run through the CMO-HMM detector.

``ImageCameraSensor`` is a ``CameraSensor`` (same geometry, latency and interface) whose ``capture`` renders the
sky and the intruder and detects it, instead of drawing from the statistical model. Search and track:

- searching: every ``FULL_FRAME_PERIOD`` frames the whole 1920 x 1080 frame goes through a full-frame detector
  (its temporal filter integrates over those frames: a target on a collision course barely moves in the image);
- tracking: after a report, a ``WINDOW_PX`` window follows the last report (plus its image velocity) at every frame,
  its filters started from the full-frame filters' state there; after ``LOST_FRAMES`` frames without a report the
  track is dropped and the search resumes.

The sky is a fixed panorama (clouds far away): host yaw and pitch move it in the image (roll is ignored for the
background). The threshold per background comes from the sensor profile when one is set, and so does the target's
shape: a profile calibrated on the faithful silhouettes (``shape = "faithful"``) is flown drawing them.
"""

from __future__ import annotations

import math

import numpy as np

from study.world.sensing.imaging import scene
from study.world.sensing.imaging.detector import Detector
from study.world.sensing.imaging.hmm import HMMDesign
from study.world.sensing.sensor import CameraSensor, PixelDetection
from study.world.sensing.sensor_profile import load_profile

WINDOW_PX = 256
FULL_FRAME_PERIOD = 10  # frames between full-frame searches (1 Hz at 10 Hz)
LOST_FRAMES = 10
# The search filter's motion per update (1 s): a target 400 m away crossing at 80 m miss moves about 13 px/s; a
# diffusion of sigma 4 px per update follows the slower ones (one filter, not the bank: the search costs the most).
SEARCH_SPREAD_PX = 4.0
MARGIN_PX = 600  # panorama margin around the frame for host yaw / pitch
DEFAULT_TAU = 8.0


def _target_class(span_m: float, shape: str = "ellipse") -> scene.TargetClass:
    """The class nearest in span (ratio), drawn as the profile's calibration drew it."""
    base = min(scene.TARGET_CLASSES.values(), key=lambda c: abs(math.log(span_m / c.span_m)))
    return scene.faithful_class(base.name) if shape == "faithful" else base


class ImageCameraSensor(CameraSensor):
    def __init__(self, params, rng: np.random.Generator) -> None:
        super().__init__(params, rng)
        self._bg = params.background
        tau, self._shape = DEFAULT_TAU, "ellipse"
        if params.profile:
            prof = load_profile(params.profile)
            tau, self._shape = prof.threshold.get(self._bg, DEFAULT_TAU), prof.shape
        self.design = HMMDesign(tau=tau)
        w, h = params.width_px, params.height_px
        self._size = (w, h)
        self._pano = scene.blur(scene.sky(w + 2 * MARGIN_PX, h + 2 * MARGIN_PX, self._bg, rng))  # the PSF, once
        self._full = Detector((h, w), self.design, spread_px=SEARCH_SPREAD_PX)
        self._window = Detector((WINDOW_PX, WINDOW_PX), self.design)
        self._k = 0
        self._track: list[float] | None = None  # u, v, du, dv of the last report
        self._missed = 0
        self._attitude0: tuple[float, float] | None = None
        self.full_frames = 0
        self.window_frames = 0

    def _sky_offset(self, host) -> tuple[int, int]:
        if self._attitude0 is None:
            self._attitude0 = (host.yaw_rad, host.pitch_rad)
        dyaw = math.remainder(host.yaw_rad - self._attitude0[0], math.tau)
        dpitch = host.pitch_rad - self._attitude0[1]
        ou = int(round(np.clip(self._camera.fx_px * dyaw, -MARGIN_PX, MARGIN_PX)))
        ov = int(round(np.clip(-self._camera.fy_px * dpitch, -MARGIN_PX, MARGIN_PX)))
        return MARGIN_PX + ou, MARGIN_PX + ov

    def capture(self, t_s, host, intruder_position_ned_m, intruder_span_m):
        p = self.params
        k, self._k = self._k, self._k + 1
        pixel, range_m = self.imaged_pixel(host, intruder_position_ned_m)
        target = _target_class(intruder_span_m, self._shape)
        visible = pixel is not None and range_m <= p.max_detection_range_m
        size = scene.target_size_px(target, range_m, self._angular_fx_px) if visible else (0.0, 0.0)
        shape = scene.target_shape(target, range_m, self._angular_fx_px) if visible else None
        contrast = scene.apparent_contrast(target.contrast, range_m) if visible else 0.0
        su, sv = self._sky_offset(host)
        w, h = self._size
        if self._track is not None:
            u, v, du, dv = self._track
            ou = int(np.clip(round(u + du - WINDOW_PX / 2), 0, w - WINDOW_PX))
            ov = int(np.clip(round(v + dv - WINDOW_PX / 2), 0, h - WINDOW_PX))
            bg = self._pano[sv + ov : sv + ov + WINDOW_PX, su + ou : su + ou + WINDOW_PX]
            image = scene.render(
                bg,
                (ou, ov),
                pixel if visible else None,
                size,
                contrast,
                self._rng,
                angle_rad=-host.roll_rad,
                background_blurred=True,
                shape=shape,
            )
            det = self._window.frame(image, (ou, ov))
            self.window_frames += 1
            if det is None:
                self._missed += 1
                if self._missed >= LOST_FRAMES:
                    self._track = None
                return None
            self._missed = 0
            self._track = [det.u_px, det.v_px, det.u_px - u, det.v_px - v]
            return self._report(t_s, det, pixel)
        if k % FULL_FRAME_PERIOD != 0:
            return None
        bg = self._pano[sv : sv + h, su : su + w]
        image = scene.render(
            bg,
            (0, 0),
            pixel if visible else None,
            size,
            contrast,
            self._rng,
            angle_rad=-host.roll_rad,
            background_blurred=True,
            shape=shape,
        )
        det = self._full.frame(image)
        self.full_frames += 1
        if det is None:
            return None
        self._start_track(det)
        return self._report(t_s, det, pixel)

    def _start_track(self, det) -> None:
        """Hand the full-frame filters' state around the report to the window's filters."""
        w, h = self._size
        ou = int(np.clip(round(det.u_px - WINDOW_PX / 2), 0, w - WINDOW_PX))
        ov = int(np.clip(round(det.v_px - WINDOW_PX / 2), 0, h - WINDOW_PX))
        self._window.reset()
        crop = self._full.bank.alpha[0][ov : ov + WINDOW_PX, ou : ou + WINDOW_PX].astype(np.float32)
        crop /= max(float(crop.sum()), 1e-30)
        for i in range(len(self._window.bank.alpha)):
            self._window.bank.alpha[i] = crop.copy()
        self._window.bank.eta[:] = float(self._full.bank.eta[0])
        self._window._origin = (ou, ov)
        self._track = [det.u_px, det.v_px, 0.0, 0.0]
        self._missed = 0
        self._full.reset()

    def _report(self, t_s, det, pixel) -> PixelDetection:
        false = pixel is None or math.hypot(det.u_px - pixel[0], det.v_px - pixel[1]) > 3.0
        return PixelDetection(t_s, det.u_px, det.v_px, false)
