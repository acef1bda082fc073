"""The console's camera image: a session on a video shows its frames with the overlay."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mediapipe")
pytest.importorskip("skimage")
pytest.importorskip("norfair")
pytest.importorskip("uvicorn")
cv2 = pytest.importorskip("cv2")

from regard.console.camera import CameraPreview  # noqa: E402
from regard.console.feed import ConsoleFeed  # noqa: E402
from regard.console.launch import serve_session  # noqa: E402
from regard.errors import ConfigError  # noqa: E402
from regard.perception.camera_model import Intrinsics  # noqa: E402
from regard.perception.frames import Frame  # noqa: E402
from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame  # noqa: E402
from regard.runtime.bus import Bus  # noqa: E402
from regard.runtime.camera_stage import CameraSettings  # noqa: E402
from regard.runtime.config import SessionConfig  # noqa: E402
from regard.runtime.session import Session  # noqa: E402


class Result:
    people = ()


def test_the_preview_keeps_a_reference_and_encodes_when_asked_at_most_max_fps() -> None:
    feed = ConsoleFeed(Bus())
    now = [0.0]
    camera = Intrinsics.from_fov(64, 48, np.radians(60.0))
    preview = CameraPreview(feed, lambda frame: camera, max_fps=5.0, clock=lambda: now[0])
    assert feed.frame() is None and feed.sample()["camera"] is False
    image = np.zeros((48, 64, 3), np.uint8)
    for k, t in enumerate((0.0, 0.1, 0.2)):
        preview(Frame(image, t, k), Result())
    assert preview.images == 0  # the runtime's thread only keeps the newest frame
    assert feed.sample()["camera"] is True and preview.images == 0
    latest = feed.frame()
    assert latest is not None and latest[0] == 0.2 and latest[1][:2] == b"\xff\xd8"
    assert feed.frame() is latest and preview.images == 1  # the same frame: not encoded again
    preview(Frame(image, 0.3, 3), Result())
    now[0] = 0.1
    assert feed.frame() is latest  # within 1/max_fps of the last image: the last one again
    now[0] = 0.25
    newer = feed.frame()
    assert newer is not None and newer[0] == 0.3 and preview.images == 2
    with pytest.raises(ConfigError, match="max_fps"):
        CameraPreview(feed, lambda frame: camera, max_fps=0.0)


@pytest.mark.slow
def test_a_video_session_shows_its_frames_in_the_console(tmp_path: Path) -> None:
    path = tmp_path / "face.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 15.0, (640, 480))
    photo = astronaut_bgr()
    for i in range(15):
        writer.write(photo_frame(photo, [Placement(280 + 3 * i, 240, 0.9)]))
    writer.release()
    config = SessionConfig(
        source=f"video:{path}", duration_s=5.0, participants=0, camera_hz=15.0, record=False
    )
    session = Session(config, camera=CameraSettings())
    server = serve_session(session, port=0)
    try:
        session.run()
        latest = server.app.feed.frame()
        assert latest is not None and latest[1][:2] == b"\xff\xd8"
        decoded = cv2.imdecode(np.frombuffer(latest[1], np.uint8), cv2.IMREAD_COLOR)
        assert decoded.shape == (480, 640, 3)
    finally:
        server.stop()
