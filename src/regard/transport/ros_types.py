"""ROS message types without ROS: hri_msgs 2.3 and regard_msgs, CDR and RIHS01 hashes.

The ``.msg`` definitions ship in ``regard/data`` (``hri_msgs`` 2.3 of ROS4HRI, unmodified, and
regard's own ``regard_msgs``); rosbags' typestore (a pure-Python, well-kept implementation of
the ROS 2 type system) parses them, serialises and deserialises CDR (with the 4-byte
encapsulation header rmw_zenoh puts on the wire) and computes the RIHS01 type hashes of REP-2016
that rmw_zenoh puts in its keys. ``std_msgs``, ``geometry_msgs`` and ``sensor_msgs`` come from
the typestore's own ROS 2 distribution (Humble by default, or Jazzy).

rosbags is imported on first use, so ``import regard`` does not need it.
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Any, Literal

from regard.errors import DependencyNotInstalled
from regard.transport.base import TransportError

__all__ = ["HRI_MSGS", "REGARD_MSGS", "RosTypes", "ros_types"]

HRI_MSGS = (
    "AudioFeatures", "BodyPosture", "EngagementLevel", "Expression", "FacialActionUnits",
    "FacialLandmarks", "Gaze", "Gesture", "Group", "IdsList", "IdsMatch", "LiveSpeech",
    "NormalizedPointOfInterest2D", "NormalizedPointOfInterest2DStamped",
    "NormalizedRegionOfInterest2D", "Skeleton2D", "SoftBiometrics",
)  # fmt: skip
"""The 17 messages of hri_msgs 2.3."""

REGARD_MSGS = (
    "GazeSample", "PersonObservation", "ObservationFrame", "BehaviorLevels", "MotorFrame",
    "DGEIScore", "SelectionState", "Guest", "GuestList", "BusMessage", "SessionStatus",
    "PersonEngagement", "EngagementState", "PersonAttention", "AttentionState",
)  # fmt: skip
"""regard's own messages (``regard_msgs/msg/...``), in dependency order."""

Distro = Literal["humble", "jazzy"]


def _msg_text(package: str, name: str) -> str:
    return (resources.files("regard") / "data" / package / "msg" / f"{name}.msg").read_text(
        encoding="utf-8"
    )


class RosTypes:
    """A typestore holding hri_msgs and regard_msgs.

    Parameters
    ----------
    distro
        The ROS 2 distribution whose standard messages (``std_msgs/Header``...) are used.
    """

    def __init__(self, distro: Distro = "humble") -> None:
        try:
            from rosbags.typesys import Stores, get_types_from_msg, get_typestore
        except ImportError as exc:
            raise DependencyNotInstalled("rosbags", "transport", "ROS message encoding") from exc
        if distro not in ("humble", "jazzy"):
            raise TransportError(f"ROS distribution must be 'humble' or 'jazzy', got {distro!r}")
        store = Stores.ROS2_HUMBLE if distro == "humble" else Stores.ROS2_JAZZY
        self.distro = distro
        self.store = get_typestore(store)
        types: dict[str, Any] = {}
        for package, names in (("hri_msgs", HRI_MSGS), ("regard_msgs", REGARD_MSGS)):
            for name in names:
                types.update(get_types_from_msg(_msg_text(package, name), f"{package}/msg/{name}"))
        self.store.register(types)
        self._hashes: dict[str, str] = {}

    def cls(self, type_name: str) -> Any:
        """The message class of ``type_name`` (a dataclass with the constants as attributes)."""
        try:
            return self.store.types[type_name]
        except KeyError:
            raise TransportError(f"unknown ROS message type {type_name!r}") from None

    def new(self, type_name: str, **fields: Any) -> Any:
        """A message of ``type_name`` from its fields."""
        try:
            return self.cls(type_name)(**fields)
        except TypeError as exc:
            raise TransportError(f"{type_name}: {exc}") from exc

    def header(self, stamp_ns: int, frame_id: str = "") -> Any:
        """A ``std_msgs/msg/Header`` stamped ``stamp_ns`` (ns since the epoch)."""
        time_cls = self.cls("builtin_interfaces/msg/Time")
        stamp = time_cls(sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000))
        return self.cls("std_msgs/msg/Header")(stamp=stamp, frame_id=frame_id)

    def serialize(self, message: Any, type_name: str) -> bytes:
        """CDR bytes (little-endian, with the encapsulation header) of ``message``."""
        try:
            return bytes(self.store.serialize_cdr(message, type_name))
        except Exception as exc:
            raise TransportError(f"cannot encode a {type_name}: {exc}") from exc

    def deserialize(self, data: bytes, type_name: str) -> Any:
        """The message encoded in ``data``."""
        try:
            return self.store.deserialize_cdr(data, type_name)
        except Exception as exc:
            raise TransportError(f"cannot decode a {type_name} ({len(data)} bytes): {exc}") from exc

    def hash(self, type_name: str) -> str:
        """The RIHS01 type hash (REP-2016) of ``type_name``."""
        value = self._hashes.get(type_name)
        if value is None:
            self.cls(type_name)
            value = str(self.store.hash_rihs01(type_name))
            self._hashes[type_name] = value
        return value

    def msgdef(self, type_name: str) -> str:
        """The full ``ros2msg`` text of ``type_name`` with its dependencies (MCAP schemas)."""
        self.cls(type_name)
        text, _ = self.store.generate_msgdef(type_name, ros_version=2)
        return str(text)


@cache
def ros_types(distro: Distro = "humble") -> RosTypes:
    """A shared :class:`RosTypes` of ``distro`` (building one parses every definition)."""
    return RosTypes(distro)
