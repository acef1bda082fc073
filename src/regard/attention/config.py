"""Configuration of the attention engine (001 §IV-A) other than the personality profile."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from regard.attention.features import VelocityNormConfig, WaveConfig
from regard.attention.filters import OneEuroConfig
from regard.attention.frames import CameraExtrinsics
from regard.attention.guestbase import GuestbaseConfig
from regard.errors import ConfigError

__all__ = ["AttentionConfig"]


@dataclass(frozen=True, slots=True)
class AttentionConfig:
    """Parameters of the attention engine other than the personality (see ``profile``)."""

    filter: OneEuroConfig = field(default_factory=OneEuroConfig)
    """Joint smoothing."""

    velocity: VelocityNormConfig = field(default_factory=VelocityNormConfig)
    """The running average maximum speeds that normalise :math:`\\hat v`."""

    wave: WaveConfig = field(default_factory=WaveConfig)
    """The wave detector."""

    guestbase: GuestbaseConfig = field(default_factory=GuestbaseConfig)
    """Memory and familiarity of the guestbase."""

    camera: CameraExtrinsics = field(default_factory=CameraExtrinsics)
    """Camera -> robot transform, applied when the skeletons come in the camera frame."""

    raised_hand_margin_m: float = 0.0
    """How far the wrist must be above the shoulder to count as raised, m (001: "raised above
    the shoulder")."""

    robot_point_m: tuple[float, float, float] = (0.0, 0.0, 1.2)
    """The point of the robot that :math:`d_{nose}` is measured to, robot frame, m. 001: "from
    the person's nose to the robot"; regard measures to the robot's head, 1.2 m above its base
    by default (a seated bust's or Pepper's head height), so that a person's height does not
    count as distance."""

    lost_after_s: float = 0.5
    """A guest unseen for longer than this is no longer present: their Φ is 0 (so the selection
    machine lets go of them) until they are seen again, s. Shorter gaps hold the last features,
    bridging single-frame dropouts."""

    theta_initial: float = 1.0
    """Habituation factor of a newly seen guest, in [0, 1]."""

    max_range_m: float = 100.0
    """A joint coordinate beyond this many metres is a depth outlier and counts as missing (001's
    camera sees 0.3-10 m); it also keeps absurd values from overflowing the filter."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.raised_hand_margin_m < math.inf:
            raise ConfigError(
                f"AttentionConfig.raised_hand_margin_m={self.raised_hand_margin_m!r} "
                "must be finite and >= 0"
            )
        if len(self.robot_point_m) != 3 or not all(math.isfinite(v) for v in self.robot_point_m):
            raise ConfigError(
                f"AttentionConfig.robot_point_m={self.robot_point_m!r} must be 3 finite numbers"
            )
        if not 0.0 < self.lost_after_s < math.inf:
            raise ConfigError(
                f"AttentionConfig.lost_after_s={self.lost_after_s!r} must be finite and > 0"
            )
        if not 0.0 < self.max_range_m < 1e6:
            raise ConfigError(
                f"AttentionConfig.max_range_m={self.max_range_m!r} is outside its range (0, 1e6)"
            )
        if not 0.0 <= self.theta_initial <= 1.0:
            raise ConfigError(
                f"AttentionConfig.theta_initial={self.theta_initial!r} is outside [0, 1]"
            )
