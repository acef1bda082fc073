"""``regard calibrate --ui`` and ``regard train --online --ui``: the console beside the terminal."""

from __future__ import annotations

import importlib.util
import math
import re
from pathlib import Path

import pytest

pytest.importorskip("uvicorn")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not all(importlib.util.find_spec(m) for m in ("cv2", "mediapipe", "skimage", "norfair")),
        reason="needs the camera extra",
    ),
]


def test_calibrate_with_the_console_prints_its_address_and_the_same_prompts(
    tmp_path: Path,
) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app
    from tests.runtime.test_calibration import _calibration_video

    video = _calibration_video(tmp_path / "calibration.avi")
    out = tmp_path / "aois.toml"
    result = CliRunner().invoke(
        build_app(),
        ["calibrate", f"video:{video}", "--settle", "1", "--fixation", "2", "--out", str(out),
         "--ui", "--ui-port", "0"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert re.search(r"^console: http://127\.0\.0\.1:\d+/$", result.output, re.MULTILINE)
    assert result.output.count(">> Please look at the robot's body.") == 2
    assert "robot_body: gaze seen in" in result.output
    assert out.is_file()


@pytest.mark.skipif(
    importlib.util.find_spec("stable_baselines3") is None, reason="needs the rl extra"
)
def test_online_training_with_the_console(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app
    from regard.engagement.aoi import AOI, AOIMap, save_aoi_map
    from tests.runtime.test_online import _video

    video = _video(tmp_path / "p.avi", 15.0)
    aois = save_aoi_map(
        AOIMap((AOI("robot_head", 0.0, math.radians(4.0), 0.2, 0.2),)), tmp_path / "aois.toml"
    )
    token = "a-long-enough-test-token-0123"
    result = CliRunner().invoke(
        build_app(),
        ["train", "--online", "--source", f"video:{video}", "--robot", "sim", "--aois", str(aois),
         "--minutes", "0.1", "--out", str(tmp_path / "run"), "--ui", "--ui-port", "0",
         "--ui-token", token],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert f"/?token={token}" in result.output
    assert "step    2" in result.output and "reward" in result.output
    assert "checkpoint at step 2" in result.output


def test_a_live_experiment_with_the_console(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app
    from regard.engagement.aoi import AOI, AOIMap, save_aoi_map
    from tests.study.test_live import _video

    video = _video(tmp_path / "p.avi", 30.0)
    aois = save_aoi_map(
        AOIMap((AOI("robot_head", 0.0, math.radians(4.0), 0.2, 0.2),)), tmp_path / "aois.toml"
    )
    out = tmp_path / "exp02"
    result = CliRunner().invoke(
        build_app(),
        ["experiment", "02", "--source", f"video:{video}", "--aois", str(aois), "--participant",
         "P03", "--out", str(out), "--inactive-s", "6", "--active-s", "6", "--settle", "0",
         "--ui", "--ui-port", "0"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert re.search(r"^console: http://127\.0\.0\.1:\d+/$", result.output, re.MULTILINE)
    assert "condition HGM" in result.output and "starting in 1..." in result.output
    assert (out / "P03" / "session.json").is_file()
