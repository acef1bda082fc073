"""Replay: re-run the engagement, attention and dialogue stages on a recording's inputs and
compare.

A recording holds the inputs (``/gaze``, ``/observations``) and what the stages made of them
(``/dgei``; ``/engagement``, ``/attention``, ``/selection``; ``/comfort``, ``/intention``,
``/dialogue``, ``/dialogue/state``). Replay feeds the recorded inputs, in recorded order, to
fresh stages built from the recorded configuration and seed (DGEI 2.0; 002's engagement HMM;
001's attention engine and selection machine; 002's comfort, intention and dialogue manager,
:class:`regard.runtime.dialogue_stage.DialogueModel`), and compares every output
with the recorded one field by field, through the same JSON encoding, so "equal" means
bit-for-bit equal floats. A difference is a regression (or a
changed configuration) and is reported with the message index and the first field that
differs.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from regard.config import from_mapping
from regard.engagement.dgei import DGEIBank, DGEIConfig
from regard.errors import DataFormatError
from regard.runtime.encoding import to_json
from regard.runtime.recorder import DamagedSpan, RecordedMessage, read_recording
from regard.runtime.stages import gaze_from_json

__all__ = ["ReplayResult", "replay_recording"]

logger = logging.getLogger(__name__)


@dataclass
class ReplayResult:
    """The outcome of a replay.

    Attributes
    ----------
    path
        The recording replayed.
    compared
        Topic -> (recorded messages, replayed messages).
    mismatches
        A line per difference (at most ``limit`` of them).
    complete
        Whether the recording was complete (a crashed one replays its prefix).
    damaged
        Stretches of the file that could not be read; only what precedes the first one is
        compared (the inputs lost to it change every later output).
    invalid
        Input messages that could not be decoded (a missing or mistyped field), or were lost
        with their channel, skipped.
    """

    path: Path
    compared: dict[str, tuple[int, int]] = field(default_factory=dict)
    mismatches: list[str] = field(default_factory=list)
    complete: bool = True
    damaged: list[DamagedSpan] = field(default_factory=list)
    invalid: int = 0

    @property
    def checked_all(self) -> bool:
        """Whether every readable output could be checked (no damage, no invalid input)."""
        return not self.damaged and self.invalid == 0

    @property
    def equal(self) -> bool:
        """Whether every replayed output equals the recorded one."""
        return not self.mismatches and all(a == b for a, b in self.compared.values())


def _first_difference(recorded: Any, replayed: Any, where: str = "") -> str | None:
    if isinstance(recorded, dict) and isinstance(replayed, dict):
        for key in sorted(set(recorded) | set(replayed)):
            diff = _first_difference(recorded.get(key), replayed.get(key), f"{where}.{key}")
            if diff is not None:
                return diff
        return None
    if recorded != replayed:
        return f"{where.lstrip('.') or 'value'}: recorded {recorded!r}, replayed {replayed!r}"
    return None


def dgei_config_from(metadata: dict[str, dict[str, str]], path: Path) -> DGEIConfig:
    """The DGEI configuration a recording was made with (defaults if it names none)."""
    text = metadata.get("engagement", {}).get("dgei")
    if text is None:
        return DGEIConfig()
    try:
        return from_mapping(DGEIConfig, json.loads(text), source=f"{path} metadata engagement.dgei")
    except json.JSONDecodeError as exc:
        raise DataFormatError(f"engagement.dgei metadata is not JSON: {exc}", path=path) from exc


def _session(metadata: dict[str, dict[str, str]]) -> dict[str, Any]:
    text = metadata.get("session", {}).get("config")
    return dict(json.loads(text)) if text else {}


def _seed(metadata: dict[str, dict[str, str]]) -> int:
    return int(_session(metadata).get("seed", 0))


def _dialogue_model(metadata: dict[str, dict[str, str]], path: Path) -> Any | None:
    """The dialogue model the session ran, or ``None`` if it ran none (older recordings)."""
    from regard.dialogue import DialogueConfig
    from regard.runtime.dialogue_stage import DIALOGUE_STREAM, DialogueModel

    session = _session(metadata)
    if not session.get("dialogue", False):
        return None
    config = from_mapping(
        DialogueConfig,
        session.get("dialogue_config", {}),
        source=f"{path} metadata session.dialogue_config",
    )
    return DialogueModel(config, np.random.default_rng([_seed(metadata), DIALOGUE_STREAM]))


def _compare(
    result: ReplayResult, topic: str, recorded: list[Any], replayed: list[Any], limit: int
) -> None:
    if not result.complete:
        # the crash may have cut the outputs of the last inputs: compare the common prefix
        replayed = replayed[: len(recorded)]
    result.compared[topic] = (len(recorded), len(replayed))
    for index, (a, b) in enumerate(zip(recorded, replayed, strict=False)):
        if len(result.mismatches) >= limit:
            return
        diff = _first_difference(a, b)
        if diff is not None:
            result.mismatches.append(f"{topic} message {index}: {diff}")


def _speech(recording: Any) -> tuple[dict[int, list[Any]], dict[int, bool]]:
    """What a listening session heard, by the log time (microseconds) of the camera frame it was
    published with: utterances and voice-activity changes."""
    from regard.runtime.dialogue_stage import heard_from_json

    heard: dict[int, list[Any]] = {}
    for m in recording.of("/speech/heard"):
        heard.setdefault(round(m.t * 1e6), []).append(heard_from_json(m.data))
    activity = {round(m.t * 1e6): bool(m.data["active"]) for m in recording.of("/speech/activity")}
    return heard, activity


def _replay_scene(recording: Any, result: ReplayResult, limit: int) -> None:
    from regard.attention.engine import AttentionEngine
    from regard.behavior.selection import SelectionMachine
    from regard.engagement.detection import EngagementDetector
    from regard.runtime.dialogue_stage import guiding_hold
    from regard.runtime.messages import AttentionSnapshot, EngagementSnapshot
    from regard.runtime.scene_stages import frame_from_json

    observed, frames = _decode_with(result, recording.of("/observations"), frame_from_json)
    stamps = [round(m.t * 1e6) for m in observed]  # log times: the speech topics' keys
    detector = EngagementDetector()
    engine = AttentionEngine(rng=np.random.default_rng([_seed(recording.metadata), 1]))
    machine = SelectionMachine()
    dialogue = _dialogue_model(recording.metadata, recording.path)
    heard, activity = _speech(recording)
    topics = ["/engagement", "/attention", "/selection"]
    if dialogue is not None:
        topics += ["/comfort", "/intention", "/dialogue", "/dialogue/state"]
    replayed: dict[str, list[Any]] = {topic: [] for topic in topics}
    voice = False
    # a trip's events reach the dialogue at the first frame after them (the guiding stage runs
    # after the dialogue in each tick)
    trips = [(round(m.t * 1e6), m.topic, m.data) for m in recording.of("/guiding")]
    trips += [(round(m.t * 1e6), m.topic, m.data) for m in recording.of("/guiding/line")]
    trips.sort(key=lambda item: (item[0], item[1]))  # the stage's order: events, then lines
    for frame, stamp in zip(frames, stamps, strict=True):
        while dialogue is not None and trips and trips[0][0] < stamp:
            _, topic, data = trips.pop(0)
            if topic == "/guiding":
                guiding_hold(dialogue.manager, data["state"], data["person_id"], data["t"])
            else:
                dialogue.manager.robot_said(data["text"], data["t"])
        detected = detector.update(frame.observations, frame.t)
        people = tuple(detected[pid] for pid in sorted(detected))
        replayed["/engagement"].append(to_json(EngagementSnapshot(frame.t, people)))
        scores = engine.update(frame.observations, frame.t, machine.person_of_interest)
        output = machine.tick(scores, frame.t)
        snapshot = tuple(scores[p] for p in scores)
        replayed["/attention"].append(to_json(AttentionSnapshot(frame.t, snapshot)))
        replayed["/selection"].append(to_json(output))
        if dialogue is not None:
            voice = activity.get(stamp, voice)
            step = dialogue.step(
                frame, people, snapshot, heard=heard.get(stamp, ()), voice_active=voice
            )
            replayed["/comfort"].append(to_json(step.comfort))
            replayed["/intention"].append(to_json(step.intention))
            replayed["/dialogue/state"].extend(to_json(x) for x in step.transitions)
            replayed["/dialogue"].extend(to_json(u) for u in step.utterances)
    for topic in topics:
        _compare(result, topic, [m.data for m in recording.of(topic)], replayed[topic], limit)


def _decode(result: ReplayResult, messages: list[RecordedMessage], decode: Any) -> list[Any]:
    """The decoded messages; one that cannot be decoded is counted in ``result.invalid``."""
    return _decode_with(result, messages, decode)[1]


def _decode_with(
    result: ReplayResult, messages: list[RecordedMessage], decode: Any
) -> tuple[list[RecordedMessage], list[Any]]:
    """The messages that could be decoded and their decoded values, in order; one that cannot
    be decoded is counted in ``result.invalid``."""
    kept: list[RecordedMessage] = []
    out: list[Any] = []
    for m in messages:
        try:
            out.append(decode(m.data))
        except (KeyError, ValueError, TypeError, AttributeError) as exc:
            if result.invalid == 0:
                logger.warning("skipping malformed %s message at %.3f s: %r", m.topic, m.t, exc)
            result.invalid += 1
            continue
        kept.append(m)
    return kept, out


def replay_recording(path: str | Path, limit: int = 20) -> ReplayResult:
    """Re-run the engagement, attention and dialogue stages on a recording and compare them.

    ``/gaze`` is replayed through DGEI 2.0 against ``/dgei``; ``/observations``, when recorded,
    through the engagement HMM, the attention engine and the selection machine against
    ``/engagement``, ``/attention`` and ``/selection``, and, when the session ran the dialogue,
    through comfort, intention and the dialogue manager against ``/comfort``, ``/intention``,
    ``/dialogue`` and ``/dialogue/state``.

    Raises
    ------
    DataFormatError
        If ``path`` is not a readable recording or holds no inputs to replay.
    """
    path = Path(path)
    topics = {"/gaze", "/dgei", "/observations", "/engagement", "/attention", "/selection"}
    topics |= {"/comfort", "/intention", "/dialogue", "/dialogue/state"}
    topics |= {"/speech/heard", "/speech/activity", "/guiding", "/guiding/line"}
    recording = read_recording(path, topics)
    result = ReplayResult(
        path,
        complete=recording.complete and not recording.damaged,
        damaged=list(recording.damaged),
        invalid=recording.invalid,
    )
    if recording.damaged:  # compare what precedes the damage, as for a crash
        cut = recording.damaged[0].after_s
        recording.messages = [m for m in recording.messages if cut is not None and m.t <= cut]
    samples = _decode(result, recording.of("/gaze"), gaze_from_json)
    frames = recording.of("/observations")
    if not samples and not frames:
        raise DataFormatError(
            "the recording has no /gaze or /observations messages to replay", path=path
        )
    if samples:
        bank = DGEIBank(dgei_config_from(recording.metadata, path))
        replayed = [to_json(score) for score in bank.update_many(samples)]
        _compare(result, "/dgei", [m.data for m in recording.of("/dgei")], replayed, limit)
    # a live session (regard train --online, experiment --source) records what the camera saw
    # but runs no scene stages: there is nothing of theirs to compare
    if frames and _session(recording.metadata).get("scene_stages", True):
        _replay_scene(recording, result, limit)
    logger.info("replayed %s: %s", path, result.compared)
    return result
