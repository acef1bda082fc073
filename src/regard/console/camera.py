"""The console's camera image: the newest processed frame with its overlay, as a JPEG in memory.

:class:`CameraPreview` is given every frame the camera stage processes, with what perception
made of it. On the runtime's thread it only keeps a reference to the newest pair (the sources
allocate a new image per frame, so the reference stays valid): no drawing, no encoding, no copy.
The console's server thread asks for the image (:meth:`ConsoleFeed.frame`) when a page fetches
it; the preview then draws the overlay (faces, ids, head axes, gaze rays:
:func:`regard.perception.overlay.draw_overlay`) and encodes a JPEG, at most ``max_fps`` times a
wall second (a page asking more often gets the last one again). Nothing is written to disk.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from regard.console.feed import ConsoleFeed
from regard.errors import ConfigError
from regard.perception.camera_model import Intrinsics
from regard.perception.frames import Frame

__all__ = ["CameraPreview"]


class CameraPreview:
    """Frames to the console's camera image.

    Parameters
    ----------
    feed
        Whose camera image this is (:meth:`ConsoleFeed.set_frame_source`).
    intrinsics
        The camera of a frame, to project the head axes and gaze rays.
    max_fps
        Images per wall second at most, in (0, 30].
    quality
        JPEG quality, 1-100.
    clock
        Wall time, s (injected for tests).
    """

    def __init__(
        self,
        feed: ConsoleFeed,
        intrinsics: Callable[[Frame], Intrinsics],
        *,
        max_fps: float = 5.0,
        quality: int = 80,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not 0.0 < max_fps <= 30.0:
            raise ConfigError(f"CameraPreview.max_fps={max_fps!r} is outside (0, 30]")
        if not 1 <= quality <= 100:
            raise ConfigError(f"CameraPreview.quality={quality!r} is outside 1-100")
        self.feed = feed
        self._intrinsics = intrinsics
        self._period = 1.0 / max_fps
        self._quality = int(quality)
        self._clock = clock
        self._last = -float("inf")
        self._lock = threading.Lock()
        self._newest: tuple[Frame, Any] | None = None
        self._encoded: tuple[Frame, Any] | None = None
        self._jpeg: tuple[float, bytes] | None = None
        self.images = 0
        """Images encoded so far."""
        feed.set_frame_source(self)

    def __call__(self, frame: Frame, result: Any) -> None:
        """Keep ``frame`` and its perception ``result`` as the newest (the runtime's thread)."""
        self._newest = (frame, result)

    @property
    def has_frame(self) -> bool:
        """Whether a frame has been given."""
        return self._newest is not None

    def latest(self) -> tuple[float, bytes] | None:
        """The newest frame as ``(t, jpeg)`` with its overlay (the console's thread), encoded
        anew at most ``max_fps`` times a second; ``None`` before the first frame."""
        with self._lock:
            newest = self._newest
            if newest is None:
                return None
            now = self._clock()
            if self._jpeg is not None and (
                self._encoded is newest or now - self._last < self._period
            ):
                return self._jpeg
            self._last = now
            self._encoded = newest
            frame, result = newest
            import cv2

            from regard.perception.overlay import draw_overlay

            image = draw_overlay(frame.image, result.people, self._intrinsics(frame))
            params = [int(cv2.IMWRITE_JPEG_QUALITY), self._quality]
            ok, jpeg = cv2.imencode(".jpg", image, params)
            if ok:
                self._jpeg = (float(frame.t), jpeg.tobytes())
                self.images += 1
            return self._jpeg
