"""The attention engine (001 §IV-A): from the skeletons in view to a curiosity score per person.

One :meth:`AttentionEngine.update` per camera frame: smooth the joints (One Euro), measure hand
and nose speeds and normalise them by their running average maximum, detect raised and waving
hands, measure the nose's distance to the robot, advance habituation with the selection
machine's feedback (eq. (2)), and score everyone with eq. (1). The whole crowd goes through
each step at once: per-person state lives in row-aligned arrays shared with the
:class:`~regard.attention.guestbase.Guestbase`.

An update with no observations still advances time (habituation restores, absent guests are
forgotten), as a tracker's per-frame update should (norfair). Bad samples (NaN or infinite
joints, a missing skeleton, time running backwards) are dropped and counted in
:attr:`AttentionEngine.stats`, never raised.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from regard.attention.curiosity import (
    FeatureContext,
    FeatureTerm,
    curiosity_score,
    default_terms,
    phi_upper_bound,
)
from regard.attention.features import (
    HAND_FEATURE,
    LEFT_EYE,
    LEFT_SHOULDER,
    LEFT_WRIST,
    NOSE,
    NOSE_FEATURE,
    RIGHT_EYE,
    RIGHT_SHOULDER,
    RIGHT_WRIST,
    TRACKED_INDEX,
    TRACKED_JOINTS,
    VelocityNormaliser,
    VelocityNormConfig,
    WaveConfig,
    WaveDetector,
    distance_factor,
    head_point,
    lateral_axis,
)
from regard.attention.filters import OneEuroConfig, OneEuroFilter
from regard.attention.frames import CameraExtrinsics
from regard.attention.guestbase import Guestbase, GuestbaseConfig
from regard.attention.habituation import habituation_step
from regard.attention.profiles import PersonalityProfile
from regard.errors import ConfigError
from regard.types import PersonObservation

__all__ = ["AttentionConfig", "AttentionEngine", "AttentionFrame", "AttentionStats",
           "PersonAttention"]

logger = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_FACE_ROWS = np.array([LEFT_EYE, RIGHT_EYE, NOSE])
_SPEED_ROWS = np.array([RIGHT_WRIST, LEFT_WRIST, NOSE])
_REFERENCE_OF_SPEED = np.array([HAND_FEATURE, HAND_FEATURE, NOSE_FEATURE])
_WRISTS = np.array([RIGHT_WRIST, LEFT_WRIST])
_SHOULDERS = np.array([RIGHT_SHOULDER, LEFT_SHOULDER])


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


@dataclass
class AttentionStats:
    """Counts of what the engine dropped or repaired (real-time loops count, never raise)."""

    frames: int = 0
    """Updates processed."""
    observations: int = 0
    """Observations received."""
    without_skeleton: int = 0
    """Observations with no skeleton (the guest is marked seen, features held)."""
    empty_skeletons: int = 0
    """Skeletons whose tracked joints were all NaN or infinite."""
    duplicate_ids: int = 0
    """Observations dropped because the same id came twice in one frame (the last one wins)."""
    time_reversals: int = 0
    """Updates whose time was before the previous one (treated as no time passing)."""
    outlier_joints: int = 0
    """Joints dropped for a coordinate beyond ``max_range_m`` (infinities included)."""


@dataclass(frozen=True, slots=True)
class PersonAttention:
    """What the attention engine concludes about one guest at one tick.

    Attributes
    ----------
    person_id
        The guest.
    t
        Time of the tick, s.
    phi
        Curiosity score Φ (001 eq. (1)); 0 while the guest is not present.
    theta
        Habituation factor Θ in [0, 1] (001 eq. (2)).
    present
        Seen within the last ``lost_after_s``.
    familiar
        The character knows this guest (001 §IV-B-1).
    been_person_of_interest
        The robot has looked at this guest during this visit.
    distance_m
        Nose to robot, m (NaN if unknown).
    raised_hands
        (right, left): wrists above the shoulders.
    waving
        (right, left): hands waving.
    speeds
        Normalised speeds :math:`\\hat v` (right wrist, left wrist, nose), in [0, cap].
    """

    person_id: str
    t: float
    phi: float
    theta: float
    present: bool
    familiar: bool
    been_person_of_interest: bool
    distance_m: float
    raised_hands: tuple[bool, bool]
    waving: tuple[bool, bool]
    speeds: tuple[float, float, float]


class AttentionFrame(Mapping[str, PersonAttention]):
    """The engine's result for one tick: a read-only mapping ``person_id -> PersonAttention``.

    It also exposes the same quantities as arrays in row order (:attr:`ids`), which the
    selection machine reads without building per-person objects.

    Attributes
    ----------
    t
        Time of the tick, s.
    ids
        Guest ids, one per row.
    phi, theta, present, familiar, been_poi, distance_m
        Shape (n,).
    raised, waving
        Shape (n, 2), (right, left).
    speeds
        Shape (n, 3), normalised (right wrist, left wrist, nose).
    face
        Shape (n, 3, 3): smoothed (left eye, right eye, nose) in the robot frame, m.
    """

    __slots__ = ("_index", "been_poi", "distance_m", "face", "familiar", "ids", "phi",
                 "present", "raised", "speeds", "t", "theta", "waving")

    def __init__(
        self,
        t: float,
        ids: Sequence[str],
        phi: FloatArray,
        *,
        theta: FloatArray | None = None,
        present: BoolArray | None = None,
        familiar: BoolArray | None = None,
        been_poi: BoolArray | None = None,
        distance_m: FloatArray | None = None,
        raised: BoolArray | None = None,
        waving: BoolArray | None = None,
        speeds: FloatArray | None = None,
        face: FloatArray | None = None,
    ) -> None:
        n = len(ids)
        self.t = float(t)
        self.ids = list(ids)
        self.phi = np.asarray(phi, dtype=np.float64).reshape(n)
        self.theta = np.ones(n) if theta is None else np.asarray(theta, dtype=np.float64)
        self.present = np.ones(n, dtype=bool) if present is None else np.asarray(present, bool)
        self.familiar = np.zeros(n, dtype=bool) if familiar is None else np.asarray(familiar, bool)
        self.been_poi = np.zeros(n, dtype=bool) if been_poi is None else np.asarray(been_poi, bool)
        self.distance_m = np.full(n, np.nan) if distance_m is None else np.asarray(distance_m)
        self.raised = np.zeros((n, 2), dtype=bool) if raised is None else np.asarray(raised)
        self.waving = np.zeros((n, 2), dtype=bool) if waving is None else np.asarray(waving)
        self.speeds = np.zeros((n, 3)) if speeds is None else np.asarray(speeds)
        self.face = np.full((n, 3, 3), np.nan) if face is None else np.asarray(face)
        self._index: dict[str, int] | None = None

    @classmethod
    def _trusted(
        cls,
        t: float,
        ids: Sequence[str],
        phi: FloatArray,
        theta: FloatArray,
        present: BoolArray,
        familiar: BoolArray,
        been_poi: BoolArray,
        distance_m: FloatArray,
        raised: BoolArray,
        waving: BoolArray,
        speeds: FloatArray,
        face: FloatArray,
    ) -> AttentionFrame:
        """The engine's constructor: arrays already of the right shapes and types, not copied."""
        frame = cls.__new__(cls)
        frame.t, frame.ids, frame.phi, frame.theta = t, list(ids), phi, theta
        frame.present, frame.familiar, frame.been_poi = present, familiar, been_poi
        frame.distance_m, frame.raised, frame.waving = distance_m, raised, waving
        frame.speeds, frame.face, frame._index = speeds, face, None
        return frame

    def row(self, person_id: str) -> int | None:
        """Row of ``person_id`` in the arrays, or ``None``."""
        if self._index is None:
            self._index = {pid: i for i, pid in enumerate(self.ids)}
        return self._index.get(person_id)

    def __getitem__(self, person_id: str) -> PersonAttention:
        i = self.row(person_id)
        if i is None:
            raise KeyError(person_id)
        return PersonAttention(
            person_id=person_id,
            t=self.t,
            phi=float(self.phi[i]),
            theta=float(self.theta[i]),
            present=bool(self.present[i]),
            familiar=bool(self.familiar[i]),
            been_person_of_interest=bool(self.been_poi[i]),
            distance_m=float(self.distance_m[i]),
            raised_hands=(bool(self.raised[i, 0]), bool(self.raised[i, 1])),
            waving=(bool(self.waving[i, 0]), bool(self.waving[i, 1])),
            speeds=(float(self.speeds[i, 0]), float(self.speeds[i, 1]), float(self.speeds[i, 2])),
        )

    def __iter__(self) -> Iterator[str]:
        return iter(self.ids)

    def __len__(self) -> int:
        return len(self.ids)

    def __repr__(self) -> str:
        scores = ", ".join(f"{pid}: {phi:.3f}" for pid, phi in zip(self.ids, self.phi, strict=True))
        return f"AttentionFrame(t={self.t:.3f}, phi={{{scores}}})"


@dataclass
class _Scratch:
    """Preallocated per-tick buffers, grown with the guestbase."""

    measured: FloatArray = field(default_factory=lambda: np.full((8, 7, 3), np.nan))

    def resize(self, capacity: int) -> None:
        self.measured = np.full((capacity, len(TRACKED_JOINTS), 3), np.nan)

    def reset_row(self, row: int) -> None:
        """Scratch rows hold nothing between ticks."""

    def move_row(self, src: int, dst: int) -> None:
        """Scratch rows hold nothing between ticks."""


class AttentionEngine:
    """001 §IV-A's attention engine for a whole scene.

    Parameters
    ----------
    profile
        The character's personality (weights and habituation rates); ``default`` if ``None``.
    config
        Everything else; defaults if ``None``.
    rng
        Randomness (familiarity draws).
    terms
        Extra feature terms available to profiles (:func:`regard.attention.curiosity.
        default_terms` if ``None``); only those the profile weights are computed.
    is_familiar
        A programmatic familiarity source, asked once per new guest; overrides
        ``config.guestbase.familiarity`` (see :class:`~regard.attention.guestbase.Guestbase`).

    Raises
    ------
    ConfigError
        The profile weights a term the engine does not have.
    """

    def __init__(
        self,
        profile: PersonalityProfile | None = None,
        config: AttentionConfig | None = None,
        rng: np.random.Generator | None = None,
        terms: Sequence[FeatureTerm] | None = None,
        is_familiar: Callable[[str], bool] | None = None,
    ) -> None:
        self.profile = profile if profile is not None else PersonalityProfile()
        self.config = config if config is not None else AttentionConfig()
        all_terms = tuple(default_terms() if terms is None else terms)
        self.phi_max = phi_upper_bound(self.profile, self.config.velocity.cap, all_terms)
        """The largest Φ this engine can produce."""
        self._terms = tuple(t for t in all_terms if self.profile.extra_weights.get(t.name, 0.0))
        self.guestbase = Guestbase(
            self.config.guestbase,
            rng=rng,
            theta_initial=self.config.theta_initial,
            is_familiar=is_familiar,
        )
        self._filter = OneEuroFilter(len(TRACKED_JOINTS), self.config.filter)
        self._waves = WaveDetector(self.config.wave)
        self._scratch = _Scratch()
        for store in (self._filter, self._waves, self._scratch):
            self.guestbase.attach(store)
        self._normaliser = VelocityNormaliser(self.config.velocity)
        cam = self.config.camera
        self._cam_r = cam.matrix.T if cam.enabled else None
        self._cam_t = np.asarray(cam.translation_m)
        self._robot_point = np.asarray(self.config.robot_point_m, dtype=np.float64)
        self._t_prev: float | None = None
        self.stats = AttentionStats()
        self.latest: AttentionFrame | None = None
        """The frame of the last update."""

    @property
    def reference_speeds_mps(self) -> tuple[float, float]:
        """Current average maximum speeds (hand, nose), m/s."""
        ref = self._normaliser.reference_mps
        return float(ref[HAND_FEATURE]), float(ref[NOSE_FEATURE])

    def reset(self) -> None:
        """Forget every guest and start again."""
        self.guestbase.clear()
        self._normaliser.reset()
        self._t_prev = None
        self.stats = AttentionStats()
        self.latest = None

    def update(
        self,
        observations: Sequence[PersonObservation],
        t: float,
        looking_at: str | None = None,
    ) -> AttentionFrame:
        """Process one frame.

        Parameters
        ----------
        observations
            The people seen in this frame (possibly none).
        t
            Time of the frame, s.
        looking_at
            The person the robot looked at since the previous update (the selection machine's
            person of interest, 001 §IV-A's feedback :math:`\\Gamma`), or ``None``.

        Returns
        -------
        AttentionFrame
            Φ, Θ and the features of every guest in memory.
        """
        stats = self.stats
        stats.frames += 1
        if not math.isfinite(t):
            stats.time_reversals += 1
            t = self._t_prev if self._t_prev is not None else 0.0
        if self._t_prev is None:
            dt = 0.0
        elif t < self._t_prev:
            stats.time_reversals += 1
            t, dt = self._t_prev, 0.0
        else:
            dt = t - self._t_prev
        self._t_prev = t
        gb = self.guestbase
        gb.expire(t)

        rows = self._ingest(observations, t)
        n = len(gb)
        if n == 0:  # an empty room: nothing to score, only time passes
            self._normaliser.observe(math.nan, math.nan, t)
            self.latest = AttentionFrame(t, [], np.zeros(0))
            return self.latest
        # _ingest filled measured[rows]; every other row stays NaN, which the filter holds.
        measured = self._scratch.measured[:n]
        valid = self._filter.update(measured, t, rows=n)
        if rows:
            measured[rows] = np.nan
            self.stats.empty_skeletons += len(rows) - int(np.count_nonzero(valid[rows].any(1)))

        joints = self._filter.position[:n]
        velocity = self._filter.velocity[:n]
        # ndarray.take rather than fancy indexing: same result, a fraction of the overhead.
        speed = self._filter.speed[:n].take(_SPEED_ROWS, axis=1)
        if rows:
            # Only fresh samples count towards the running maxima (speeds are >= 0).
            right, left, nose = np.maximum.reduce(speed * valid.take(_SPEED_ROWS, axis=1)).tolist()
            self._normaliser.observe(max(right, left), nose, t)
        else:
            self._normaliser.observe(math.nan, math.nan, t)
        ref = self._normaliser.reference_mps
        speeds = np.minimum(speed / ref.take(_REFERENCE_OF_SPEED), self.config.velocity.cap)

        z = joints[:, :, 2]
        margin = self.config.raised_hand_margin_m
        raised = z.take(_WRISTS, axis=1) > z.take(_SHOULDERS, axis=1) + margin
        if raised.any():
            wrists = velocity.take(_WRISTS, axis=1)[:, :, :2]
            lateral = np.einsum("ijk,ik->ij", wrists, lateral_axis(joints))
            waving = self._waves.update(lateral, raised, dt)
        else:  # the common case: nobody can be waving, skip the detector's arithmetic
            waving = self._waves.rest(n)

        head = head_point(joints) - self._robot_point
        distance = np.sqrt(np.einsum("ij,ij->i", head, head))
        f = distance_factor(distance, self.profile.distance_decay_per_m)

        looked = np.zeros(n, dtype=bool)
        if looking_at is not None:
            row = gb.get_row(looking_at)
            if row is not None:
                looked[row] = True
                gb.been_poi[row] = True
        prof = self.profile
        theta = habituation_step(gb.theta[:n], looked, prof.m_hab_per_s, prof.m_rest_per_s, dt)
        gb.theta[:n] = theta

        extra: dict[str, FloatArray] | None = None
        if self._terms:
            context = FeatureContext(t, gb.observation, joints, waving)
            extra = {term.name: term.values(context) for term in self._terms}
        present = t - gb.last_seen[:n] <= self.config.lost_after_s
        phi = curiosity_score(
            theta, f, raised[:, 0], raised[:, 1], speeds[:, 0], speeds[:, 1], speeds[:, 2],
            prof, extra,
        )
        # Bounded by construction; fmax/fmin (which also turn NaN into 0) guard against an
        # extra term that breaks its [0, max_value] contract.
        phi = np.fmin(np.fmax(phi, 0.0), self.phi_max)
        phi *= present
        gb.phi[:n] = phi
        face = joints.take(_FACE_ROWS, axis=1)
        gb.face[:n] = face

        frame = AttentionFrame._trusted(
            t, gb.ids, phi, theta, present, gb.familiar[:n].copy(), gb.been_poi[:n].copy(),
            distance, raised, waving, speeds, face,
        )
        self.latest = frame
        return frame

    def _ingest(self, observations: Sequence[PersonObservation], t: float) -> list[int]:
        """Register this frame's people and write their joints into the scratch buffer."""
        gb = self.guestbase
        get_row = gb.get_row
        observed: list[int] = []
        rows: list[int] = []
        positions = []
        for obs in observations:
            row = get_row(obs.person_id)
            if row is None:
                row = gb.add(obs.person_id, t)
                logger.debug("guest %s appeared at t=%.3f", obs.person_id, t)
            observed.append(row)
            gb.observation[row] = obs
            skeleton = obs.skeleton
            if skeleton is not None:
                gb.skeleton[row] = skeleton
                rows.append(row)
                positions.append(skeleton.positions)
        stats = self.stats
        stats.observations += len(observed)
        stats.without_skeleton += len(observed) - len(rows)
        stats.duplicate_ids += len(observed) - len(set(observed))
        if observed:
            gb.last_seen[observed] = t
        if rows:
            tracked = np.stack(positions).take(TRACKED_INDEX, axis=1)
            limit = self.config.max_range_m
            if not np.abs(tracked).max() <= limit:  # also true when NaN is present
                with np.errstate(invalid="ignore"):
                    far = ~(np.abs(tracked) <= limit)
                outliers = far & ~np.isnan(tracked)
                stats.outlier_joints += int(np.count_nonzero(outliers.any(axis=-1)))
                tracked[far.any(axis=-1)] = np.nan
            if self._cam_r is not None:
                tracked = tracked @ self._cam_r + self._cam_t
            # A later duplicate of an id overwrites the earlier one: the last one wins.
            self._scratch.measured[rows] = tracked
        return rows
