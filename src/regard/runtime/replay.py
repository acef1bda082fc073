"""Replay: re-run the engagement stage on a recording's inputs and compare with its outputs.

A recording holds the inputs (``/gaze``) and what the stages made of them (``/dgei``). Replay
feeds the recorded samples, in recorded order, to a fresh DGEI bank built from the recorded
configuration, and compares every score with the recorded one field by field, through the same
JSON encoding, so "equal" means bit-for-bit equal floats. A difference is a regression (or a
changed configuration) and is reported with the message index and the first field that
differs.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from regard.config import from_mapping
from regard.engagement.dgei import DGEIBank, DGEIConfig
from regard.errors import DataFormatError
from regard.runtime.encoding import to_json
from regard.runtime.recorder import read_recording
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
    """

    path: Path
    compared: dict[str, tuple[int, int]] = field(default_factory=dict)
    mismatches: list[str] = field(default_factory=list)
    complete: bool = True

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


def replay_recording(path: str | Path, limit: int = 20) -> ReplayResult:
    """Re-run DGEI 2.0 on the recorded ``/gaze`` and compare with the recorded ``/dgei``.

    Raises
    ------
    DataFormatError
        If ``path`` is not a readable recording or holds no ``/gaze`` messages.
    """
    path = Path(path)
    recording = read_recording(path, {"/gaze", "/dgei"})
    result = ReplayResult(path, complete=recording.complete)
    samples = [gaze_from_json(m.data) for m in recording.of("/gaze")]
    if not samples:
        raise DataFormatError("the recording has no /gaze messages to replay", path=path)
    recorded = [m.data for m in recording.of("/dgei")]
    bank = DGEIBank(dgei_config_from(recording.metadata, path))
    replayed = [to_json(score) for score in bank.update_many(samples)]
    if not recording.complete:
        # the crash may have cut the outputs of the last inputs: compare the common prefix
        replayed = replayed[: len(recorded)]
    result.compared["/dgei"] = (len(recorded), len(replayed))
    for index, (a, b) in enumerate(zip(recorded, replayed, strict=False)):
        diff = _first_difference(a, b)
        if diff is not None:
            result.mismatches.append(f"/dgei message {index}: {diff}")
            if len(result.mismatches) >= limit:
                break
    logger.info("replayed %s: %s", path, result.compared)
    return result
