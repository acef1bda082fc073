"""Scenes: people coming and going around the robot, seen through its camera (001, 002).

``build_scene(name, seed, fps=15.0)`` returns a :class:`Scene`; ``Scene.step(robot)`` advances by
one frame (``1 / fps`` seconds) and returns the :class:`~regard.types.PersonObservation`\\ s the
camera delivers, with field of view, noise, misses and id switches applied
(:mod:`regard.sim.sensor`) and the ground truth of each person in ``PersonObservation.truth``.
``robot`` is a :class:`~regard.sim.robot.RobotView` (``None``: a still robot looking ahead); the
people react to where it looks and how loud it is (:mod:`regard.sim.people`).

Each scene repeats a cycle of scripted characters (every ``cycle_s`` seconds a new cast, new
people, drawn from the distributions of :mod:`regard.sim.casting`, so that no two cycles and
no two seeds play the same people) and adds random passers-by as a Poisson process, so it runs
for as long as asked:

``reading``
    001 §IV's elderly man reading on a bench: passers-by at 2.5-8 m at varied speeds, a person
    who comes close (0.75-1.05 m) and stares for a while, a familiar person who walks up, waves
    and says hello, a jogger.
``shop``
    002 §4.1's retail scene: customers browsing shelves (looking away), one who wants help
    (``help-k``: walks along an aisle, turns to the robot, waits to be looked at, asks, stays
    4-40 s, sometimes leaves and comes back, sometimes stands where the camera sees them
    poorly), one who raises a hand, one who just passes by.
``crowd``
    Ten people wandering in view at all times, coming and going: a load test (bench/sim.py).

When the robot guides someone (:meth:`Scene.guide`, a customer who asked where something is), that
person follows it by the follow model of :mod:`regard.sim.following`, and the camera sees the
scene from where the robot's base stands (:attr:`regard.sim.robot.RobotView.pose`; the scene's
frame is the robot's rest frame).

Ground truth (``GroundTruth.engaged`` and ``intention`` of 002 Table 3) is labelled as a human
annotator would (the rule is in :mod:`regard.sim.people`): engaged from the moment a person on
an engaged leg of their script turns to the robot (or gestures, or speaks) until they turn away
to leave, glances down during the interaction included; otherwise ``"unawareness"``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from regard.errors import ConfigError
from regard.sim.casting import ReadingCasting, ShopCasting, reading_cast, shop_cast
from regard.sim.following import Follow, FollowConfig, facing, to_robot_frame
from regard.sim.people import PersonScript, PersonTruth, SyntheticPerson, Waypoint
from regard.sim.robot import RobotView
from regard.sim.sensor import Sensor, SensorConfig
from regard.types import PersonObservation

__all__ = ["SCENES", "Casting", "Scene", "SceneRecipe", "build_scene"]

Casting = ShopCasting | ReadingCasting
"""The distributions a scene's cast is drawn from (:mod:`regard.sim.casting`)."""

Cast = Callable[[int, float, np.random.Generator, Any], list[PersonScript]]
"""(cycle index, cycle start time, rng, casting or None) -> the scripted characters of that
cycle."""


@dataclass(frozen=True, slots=True)
class SceneRecipe:
    """What makes a scene: its scripted cast, random passers-by and how many people to keep."""

    name: str
    description: str
    cycle_s: float
    """Period of the scripted cast, seconds."""
    cast: Cast
    """The scripted characters of each cycle."""
    passer_rate_per_min: float
    """Random passers-by per minute (Poisson)."""
    min_people: int = 0
    """Spawn passers-by at once whenever fewer than this many people are present."""
    casting: type[ShopCasting] | type[ReadingCasting] | None = None
    """The type of the distributions its cast takes (None: no scripted cast)."""


def _passer(key: str, t: float, rng: np.random.Generator) -> PersonScript:
    """Someone walking across the view, left to right or right to left, at 2.5-8 m."""
    side = 1.0 if rng.random() < 0.5 else -1.0
    x0 = float(rng.uniform(2.5, 8.0))
    x1 = float(np.clip(x0 + rng.normal(0.0, 1.0), 2.0, 9.0))
    speed = float(np.clip(rng.normal(1.3, 0.25), 0.6, 2.2))
    waypoints: list[Waypoint] = []
    if rng.random() < 0.15:
        # Stops on the way for a moment (a phone, a shop window) and looks away.
        waypoints.append(
            Waypoint(
                x=(x0 + x1) / 2,
                y=float(rng.uniform(-2.0, 2.0)),
                speed_mps=speed,
                dwell_s=float(rng.uniform(2.0, 6.0)),
                look="away",
            )
        )
    waypoints.append(Waypoint(x=x1, y=-side * 9.0, speed_mps=speed))
    return PersonScript(
        key=key,
        enter_t=t,
        start=(x0, side * 9.0),
        waypoints=tuple(waypoints),
        height_m=float(np.clip(rng.normal(1.70, 0.08), 1.45, 2.0)),
        glance_rate_per_min=float(rng.uniform(0.5, 4.0)),
    )


def _wanderer(key: str, t: float, rng: np.random.Generator) -> PersonScript:
    """Someone who walks into the view, wanders between a few spots in it, and leaves."""
    tan = math.tan(math.radians(45.0))
    side = 1.0 if rng.random() < 0.5 else -1.0
    x0 = float(rng.uniform(3.0, 7.0))
    speed = float(np.clip(rng.normal(1.1, 0.25), 0.5, 2.0))
    waypoints = []
    for _ in range(int(rng.integers(2, 5))):
        x = float(rng.uniform(1.5, 8.0))
        look = ("path", "away", "robot")[int(rng.choice(3, p=(0.5, 0.35, 0.15)))]
        waypoints.append(
            Waypoint(
                x=x,
                y=float(rng.uniform(-0.8, 0.8)) * x * tan,
                speed_mps=speed,
                dwell_s=float(rng.uniform(0.0, 4.0)),
                look=look,
            )
        )
    waypoints.append(Waypoint(x=float(rng.uniform(3.0, 7.0)), y=-side * 9.0, speed_mps=speed))
    return PersonScript(
        key=key,
        enter_t=t,
        start=(x0, side * (x0 * math.tan(math.radians(55.0)) + 0.5)),
        waypoints=tuple(waypoints),
        height_m=float(np.clip(rng.normal(1.70, 0.08), 1.45, 2.0)),
        glance_rate_per_min=float(rng.uniform(0.5, 4.0)),
    )


def _no_cast(k: int, t0: float, rng: np.random.Generator, casting: Any) -> list[PersonScript]:
    return []


SCENE_RECIPES: Mapping[str, SceneRecipe] = MappingProxyType(
    {
        "reading": SceneRecipe(
            "reading",
            "001's elderly man reading: passers-by, a person who comes close, a familiar waver",
            cycle_s=60.0,
            cast=reading_cast,
            passer_rate_per_min=5.0,
            casting=ReadingCasting,
        ),
        "shop": SceneRecipe(
            "shop",
            "002's shop: browsing customers, one who wants help, one who raises a hand, a passer",
            cycle_s=60.0,
            cast=shop_cast,
            passer_rate_per_min=2.0,
            casting=ShopCasting,
        ),
        "crowd": SceneRecipe(
            "crowd",
            "ten people wandering in view at all times (load test)",
            cycle_s=60.0,
            cast=_no_cast,
            passer_rate_per_min=0.0,
            min_people=10,
        ),
    }
)

SCENES: Mapping[str, str] = MappingProxyType(
    {name: recipe.description for name, recipe in SCENE_RECIPES.items()}
)
"""Scene names -> one-line descriptions."""


class Scene:
    """A running scene: call :meth:`step` once per frame.

    Parameters
    ----------
    recipe
        What happens in it.
    seed
        Seed of everything random in it (people, sensor).
    fps
        Frames per second.
    sensor
        The camera model; defaults to :class:`SensorConfig`.
    casting
        The distributions of its cast (of the recipe's ``casting`` type); None: the defaults.
    """

    def __init__(
        self,
        recipe: SceneRecipe,
        seed: int,
        *,
        fps: float = 15.0,
        sensor: SensorConfig | None = None,
        casting: Casting | None = None,
    ) -> None:
        if not (math.isfinite(fps) and 1.0 <= fps <= 240.0):
            raise ConfigError(f"scene fps={fps!r} is outside [1, 240]")
        if casting is not None and (recipe.casting is None or type(casting) is not recipe.casting):
            wanted = "no casting" if recipe.casting is None else recipe.casting.__name__
            raise ConfigError(
                f"scene {recipe.name!r} takes {wanted}, got a {type(casting).__name__}"
            )
        self.casting = casting
        self.recipe = recipe
        self.name = recipe.name
        self.fps = float(fps)
        self._seed = seed
        root = np.random.SeedSequence(seed)
        people_ss, sensor_ss, cast_ss, follow_ss = root.spawn(4)  # the first 3 as before
        self._follow_rng = np.random.default_rng(follow_ss)
        self.follow_config = FollowConfig()
        """How the people of the scene follow a guiding robot (:mod:`regard.sim.following`)."""
        self._follower: tuple[SyntheticPerson, Follow] | None = None
        self._rng = np.random.default_rng(people_ss)
        self._cast_rng = np.random.default_rng(cast_ss)
        self.sensor = Sensor(sensor, np.random.default_rng(sensor_ss))
        self._frame = 0
        self._cycle = -1
        self._people: list[SyntheticPerson] = []
        self._pending: list[PersonScript] = []
        self._spawned = 0
        self.truths: list[PersonTruth] = []
        """Ground truth of everyone present in the last frame (in view or not)."""

    @property
    def t(self) -> float:
        """Time of the last frame, seconds (0 before the first step)."""
        return self._frame / self.fps

    def familiar(self, person_id: str) -> bool:
        """Ground truth: whether track ``person_id`` currently follows a familiar person."""
        key = self.sensor.id_of.get(person_id)
        return any(p.script.familiar for p in self._people if p.script.key == key)

    def guide(self, person_id: str) -> Follow | None:
        """The robot starts guiding the person seen as track ``person_id``: from the next frame
        they follow it (:class:`~regard.sim.following.Follow`, drawn from the scene's own
        stream). ``None`` when no such person is present."""
        key = self.sensor.id_of.get(person_id)
        person = next((p for p in self._people if p.script.key == key and not p.gone), None)
        if person is None:
            return None
        if self._follower is not None:
            self._follower[1].end(self.t)
        follow = Follow(self.t, self._follow_rng, self.follow_config)
        person.follow = follow
        self._follower = (person, follow)
        return follow

    def end_guide(self) -> None:
        """The guided trip ended: the follower thanks the robot and leaves."""
        if self._follower is not None:
            self._follower[1].end(self.t)

    def step(self, robot: RobotView | None = None) -> list[PersonObservation]:
        """Advance one frame and return what the camera sees (from where the robot's base
        stands, :attr:`RobotView.pose`)."""
        view = robot if robot is not None else RobotView()
        if self._follower is not None and self._follower[0].gone:
            self._follower = None
        if self._follower is not None:
            person, follow = self._follower
            follow.travel_heading = view.pose[2]
            if follow.engaged:  # the guide keeps the person it leads in view
                turn = facing(view.pose, person.position)
                view = dataclasses.replace(view, pose=(view.pose[0], view.pose[1], turn))
        dt = 1.0 / self.fps
        self._frame += 1
        t = self.t
        self._spawn(t, dt)
        truths: list[PersonTruth] = []
        for person in self._people:
            truth = person.step(t, dt, view)
            if truth is not None:
                truths.append(truth)
        self._people = [p for p in self._people if not p.gone]
        if view.pose != (0.0, 0.0, 0.0):
            truths = [to_robot_frame(truth, view.pose) for truth in truths]
        self.truths = truths
        return self.sensor.observe(truths, t)

    def _spawn(self, t: float, dt: float) -> None:
        recipe = self.recipe
        cycle = int(t // recipe.cycle_s)
        if cycle > self._cycle:
            self._cycle = cycle
            self._pending.extend(
                recipe.cast(cycle, cycle * recipe.cycle_s, self._cast_rng, self.casting)
            )
        ready = [s for s in self._pending if s.enter_t <= t]
        self._pending = [s for s in self._pending if s.enter_t > t]
        for script in ready:
            self._add(script)
        if recipe.passer_rate_per_min > 0 and (
            self._rng.random() < recipe.passer_rate_per_min / 60.0 * dt
        ):
            self._add(_passer(f"passer-{self._spawned}", t, self._rng))
        while len(self._people) < recipe.min_people:
            self._add(_wanderer(f"walker-{self._spawned}", t, self._rng))

    def _add(self, script: PersonScript) -> None:
        self._spawned += 1
        rng = np.random.default_rng([self._seed, self._spawned])
        self._people.append(SyntheticPerson(script, rng))


def build_scene(
    name: str,
    seed: int,
    *,
    fps: float = 15.0,
    sensor: SensorConfig | None = None,
    casting: Casting | None = None,
) -> Scene:
    """The scene called ``name`` (one of :data:`SCENES`), seeded by ``seed``.

    ``casting`` replaces the default distributions of its scripted people: a
    :class:`~regard.sim.casting.ShopCasting` for ``shop``, a
    :class:`~regard.sim.casting.ReadingCasting` for ``reading``.

    Raises
    ------
    ConfigError
        For an unknown name (naming the known ones), a negative seed or a casting of the wrong
        kind for the scene.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"scene seed must be an integer >= 0, got {seed!r}")
    try:
        recipe = SCENE_RECIPES[name]
    except KeyError:
        raise ConfigError(
            f"unknown scene {name!r}; known scenes: {', '.join(sorted(SCENE_RECIPES))}"
        ) from None
    return Scene(recipe, seed, fps=fps, sensor=sensor, casting=casting)
