"""A scripted world for dialogue tests: people whose engagement, words and voice are given,
their comfort tracked by the real :class:`~regard.engagement.comfort.ComfortTracker`."""

from __future__ import annotations

from collections.abc import Mapping

from regard.dialogue import DialogueInputs, DialogueManager, Utterance
from regard.engagement.comfort import ComfortConfig, ComfortTracker
from regard.engagement.intention import IntentionState


class World:
    """Drives a :class:`DialogueManager` frame by frame at ``fps``."""

    def __init__(
        self, manager: DialogueManager, fps: float = 15.0, comfort: ComfortConfig | None = None
    ) -> None:
        self.manager = manager
        self.fps = fps
        self.comfort = comfort
        self.frame = 0
        self.trackers: dict[str, ComfortTracker] = {}
        self.said: list[Utterance] = []
        self.readings: dict[str, list] = {}

    @property
    def t(self) -> float:
        return self.frame / self.fps

    def step(
        self,
        engaged: Mapping[str, bool],
        *,
        say: Mapping[str, str] | None = None,
        speaking: frozenset[str] = frozenset(),
        intention: Mapping[str, IntentionState] | None = None,
        naturalness: Mapping[str, float] | None = None,
        distance_m: Mapping[str, float] | None = None,
    ) -> list[Utterance]:
        """One frame: ``engaged`` lists the people in view (True: engaged)."""
        t = self.t
        people = {}
        for person_id, is_engaged in engaged.items():
            tracker = self.trackers.setdefault(person_id, ComfortTracker(self.comfort))
            reading = tracker.update(is_engaged, t)
            self.readings.setdefault(person_id, []).append(reading)
            people[person_id] = DialogueInputs(
                reading,
                intention=(intention or {}).get(person_id),
                naturalness=(naturalness or {}).get(person_id),
                utterance=(say or {}).get(person_id),
                speaking=person_id in speaking,
                distance_m=(distance_m or {}).get(person_id),
            )
        out = self.manager.update(t, people)
        self.said.extend(out)
        self.frame += 1
        return out

    def run(self, seconds: float, engaged: Mapping[str, bool], **first: object) -> list[Utterance]:
        """``seconds`` of frames with the same engagement; ``first`` (say=..., naturalness=...)
        applies to the first frame only, ``speaking`` to all of them."""
        speaking = first.pop("speaking", frozenset())
        out: list[Utterance] = []
        for k in range(round(seconds * self.fps)):
            kwargs = first if k == 0 else {}
            out += self.step(engaged, speaking=speaking, **kwargs)  # type: ignore[arg-type]
        return out
