"""A recording exported as a ROS 2 bag (MCAP storage, ros2msg schemas, CDR)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rosbags")

from regard.errors import ConfigError
from regard.runtime.config import SessionConfig
from regard.runtime.ros2bag import export_ros2bag
from regard.runtime.session import Session


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("runs")
    cfg = SessionConfig(source="sim:crowd", duration_s=3.0, out_dir=str(out), policy="heuristic")
    summary = Session(cfg).run()
    assert summary.recording is not None
    return summary.recording


@pytest.mark.slow
def test_the_bag_holds_rep155_and_regard_topics(recording: Path, tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from regard.runtime.recorder import read_recording

    bag = tmp_path / "bag"
    result = export_ros2bag(recording, bag)
    recorded = read_recording(recording).topics()
    assert result.messages["/regard/motor"] == recorded["/motor"]
    assert result.messages["/regard/observations"] == recorded["/observations"]
    assert result.messages["/humans/persons/tracked"] == recorded["/observations"]
    assert any(t.endswith("/engagement_status") for t in result.messages)
    assert result.messages["/regard/attention"] == recorded["/attention"]
    assert result.messages["/regard/engagement"] == recorded["/engagement"]
    assert "/comfort" in result.skipped
    # rosbags reads it back with the schemas embedded in the bag only
    with Reader(bag) as reader:
        assert reader.message_count == sum(result.messages.values())
        connections = {c.topic: c for c in reader.connections}
        store = get_typestore(Stores.EMPTY)
        from rosbags.typesys import get_types_from_msg

        for connection in reader.connections:
            store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        tracked = connections["/humans/persons/tracked"]
        for _, _, raw in reader.messages(connections=[tracked]):
            message = store.deserialize_cdr(raw, tracked.msgtype)
            assert all(isinstance(i, str) for i in message.ids)
    (mcap_file,) = bag.glob("*.mcap")
    with mcap_file.open("rb") as handle:
        reader = make_reader(handle)
        assert reader.get_header().profile == "ros2"
        schemas = reader.get_summary().schemas.values()
        assert {s.encoding for s in schemas} == {"ros2msg"}
        assert {c.message_encoding for c in reader.get_summary().channels.values()} == {"cdr"}
    assert "version: 8" in (bag / "metadata.yaml").read_text()


def test_an_existing_directory_is_refused(recording: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="exists; a ROS 2 bag is written into a new directory"):
        export_ros2bag(recording, tmp_path)


@pytest.mark.slow
def test_cli_export_to_ros2bag(recording: Path, tmp_path: Path) -> None:
    target = tmp_path / "out-bag"
    done = subprocess.run(
        [sys.executable, "-c", "from regard.cli.main import main; main()", "export",
         str(recording), "--to", "ros2bag", "--out", str(target)],
        capture_output=True, text=True, timeout=300, env={"COLUMNS": "200", **_env()},
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert "/humans/persons/tracked" in done.stdout
    assert (target / "metadata.yaml").exists()


def _env() -> dict[str, str]:
    import os

    return {k: v for k, v in os.environ.items() if k != "COLUMNS"}
