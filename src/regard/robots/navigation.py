"""Guiding on a 2-D site map: named places, an occupancy grid, A* routes, and their driving.

A :class:`SiteMap` is a floor (``width_m`` x ``height_m``) with rectangular obstacles (shelves,
counters) and named places (``regard/data/maps/shop.toml``: one per entry of the shop domain's
catalogues), read with :func:`load_site_map`. :func:`plan_route` finds the shortest path on an
8-connected occupancy grid whose obstacles are inflated by the robot's radius (A* with the octile
heuristic, Hart, Nilsson & Raphael 1968), then keeps only the corners that line of sight needs
(the waypoints a base drives between).

Two drivers use routes:

- :class:`SimNavigator`, for the simulated robot: the base moves along the route at
  ``speed_m_s`` as the robot's clock advances; :meth:`SimNavigator.status` says where it is and
  how far is left;
- :class:`NaoqiNavigator`, for Pepper: each leg of the route goes to
  ``ALNavigation.navigateTo(x, y, theta)`` in FRAME_ROBOT (metres, radians; NAOqi 2.5
  ALNavigation API), one after the other, asynchronously, the pose dead-reckoned from the legs
  that succeeded.

Why not a library: the usual planners (ROS nav2, OMPL, python-pathfinding) bring either ROS or a
grid/graph API that is as long as this A*; a shop floor of 120 x 80 cells needs nothing more.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from regard.config import load_toml
from regard.errors import ConfigError
from regard.types import CommandResult

__all__ = [
    "HOME",
    "NaoqiNavigator",
    "NavigationStatus",
    "Route",
    "SimNavigator",
    "SiteMap",
    "load_site_map",
    "plan_route",
    "route_places",
    "site_map_from_mapping",
]

logger = logging.getLogger(__name__)

Point = tuple[float, float]

HOME = "home"
"""The place name of the map's ``home`` (where the robot waits; it returns there after guiding,
and the simulated base ends a trip there facing +x, as it started)."""


@dataclass(frozen=True, slots=True)
class SiteMap:
    """A floor with obstacles and named places, metres in the map frame.

    Attributes
    ----------
    name
        The map's name.
    width_m, height_m
        Size of the floor, m.
    resolution_m
        Grid cell size, m.
    robot_radius_m
        Obstacles are inflated by this, m, so routes keep the base clear of them.
    home
        Where the robot starts and returns to, m.
    obstacles
        Name -> (x_min, y_min, x_max, y_max), m.
    places
        Name -> (x, y), m.
    source
        Where it was read from (for messages).
    """

    name: str
    width_m: float
    height_m: float
    resolution_m: float
    robot_radius_m: float
    home: Point
    obstacles: Mapping[str, tuple[float, float, float, float]] = field(
        default_factory=lambda: MappingProxyType({})
    )
    places: Mapping[str, Point] = field(default_factory=lambda: MappingProxyType({}))
    source: str = "<mapping>"

    def __post_init__(self) -> None:
        where = self.source
        if not (self.width_m > 0 and self.height_m > 0):
            raise ConfigError(f"{where}: [map] width_m and height_m must be > 0")
        if not 0.01 <= self.resolution_m <= 1.0:
            raise ConfigError(
                f"{where}: [map].resolution_m={self.resolution_m} is outside [0.01, 1] m"
            )
        if not 0.0 <= self.robot_radius_m <= 2.0:
            raise ConfigError(
                f"{where}: [map].robot_radius_m={self.robot_radius_m} is outside [0, 2] m"
            )
        grid = self.grid()
        for name, point in {
            "[map].home": self.home,
            **{f"[places].{k}": v for k, v in self.places.items()},
        }.items():
            if not self.inside(point):
                raise ConfigError(
                    f"{where}: {name}={list(point)} is outside the "
                    f"{self.width_m} x {self.height_m} m floor"
                )
            if grid[self.cell(point)]:
                raise ConfigError(
                    f"{where}: {name}={list(point)} lies inside an obstacle "
                    f"(or within robot_radius_m={self.robot_radius_m} of one)"
                )

    @property
    def shape(self) -> tuple[int, int]:
        """Grid cells along (x, y)."""
        return (
            math.ceil(self.width_m / self.resolution_m - 1e-9),
            math.ceil(self.height_m / self.resolution_m - 1e-9),
        )

    def inside(self, point: Point) -> bool:
        """Whether ``point`` lies on the floor."""
        return 0.0 <= point[0] <= self.width_m and 0.0 <= point[1] <= self.height_m

    def cell(self, point: Point) -> tuple[int, int]:
        """The grid cell of ``point``."""
        nx, ny = self.shape
        return (
            min(nx - 1, max(0, int(point[0] / self.resolution_m))),
            min(ny - 1, max(0, int(point[1] / self.resolution_m))),
        )

    def center(self, cell: tuple[int, int]) -> Point:
        """The centre of a grid cell, m."""
        return ((cell[0] + 0.5) * self.resolution_m, (cell[1] + 0.5) * self.resolution_m)

    def grid(self) -> npt.NDArray[Any]:
        """Occupancy, shape (nx, ny), ``True`` where the base may not be: inside an obstacle
        inflated by ``robot_radius_m``, or that close to the walls."""
        nx, ny = self.shape
        xs = (np.arange(nx) + 0.5) * self.resolution_m
        ys = (np.arange(ny) + 0.5) * self.resolution_m
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        r = self.robot_radius_m
        blocked = (gx < r) | (gy < r) | (gx > self.width_m - r) | (gy > self.height_m - r)
        for x0, y0, x1, y1 in self.obstacles.values():
            dx = np.maximum(np.maximum(x0 - gx, 0.0), gx - x1)
            dy = np.maximum(np.maximum(y0 - gy, 0.0), gy - y1)
            blocked |= dx * dx + dy * dy < r * r + 1e-12
        return blocked

    def place(self, name: str) -> Point:
        """The place called ``name`` (case-insensitive); ``"home"`` is :attr:`home` unless a
        place has that name.

        Raises
        ------
        ConfigError
            No such place; the message lists the known ones.
        """
        if name in self.places:
            return self.places[name]
        for key, value in self.places.items():
            if key.lower() == name.strip().lower():
                return value
        if name.strip().lower() == HOME:
            return self.home
        raise ConfigError(
            f"{self.source}: no place {name!r} on the {self.name!r} map; known: "
            f"{', '.join(sorted(self.places))}"
        )


def load_site_map(name_or_path: str | Path = "shop") -> SiteMap:
    """A bundled map by name (``"shop"``) or a map TOML file by path.

    Raises
    ------
    ConfigError
        The file is missing or malformed; the message names the file and the field.
    """
    text = str(name_or_path)
    if isinstance(name_or_path, str) and "/" not in text and not text.endswith(".toml"):
        folder = resources.files("regard").joinpath("data").joinpath("maps")
        bundled = folder.joinpath(f"{text}.toml")
        if not bundled.is_file():
            known = sorted(
                p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")
            )
            raise ConfigError(f"no bundled site map {text!r}; known: {', '.join(known)}")
        with resources.as_file(bundled) as path:
            return site_map_from_mapping(load_toml(path), source=str(path))
    return site_map_from_mapping(load_toml(Path(name_or_path)), source=str(name_or_path))


def _numbers(value: Any, n: int, where: str) -> tuple[float, ...]:
    if (
        not isinstance(value, list)
        or len(value) != n
        or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)
    ):
        raise ConfigError(f"{where}: expected {n} numbers, got {value!r}")
    return tuple(float(v) for v in value)


def site_map_from_mapping(data: Mapping[str, Any], source: str = "<mapping>") -> SiteMap:
    """Build and check a :class:`SiteMap` from parsed TOML (errors name ``source`` and field)."""
    head = data.get("map")
    if not isinstance(head, Mapping):
        raise ConfigError(f"{source}: [map]: missing")
    unknown = sorted(set(data) - {"map", "obstacles", "places"})
    if unknown:
        raise ConfigError(
            f"{source}: unknown table(s) {', '.join(unknown)}; known: map, obstacles, places"
        )

    def number(key: str, default: float | None = None) -> float:
        value = head.get(key, default)
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{source}: [map].{key}: expected a number, got {value!r}")
        return float(value)

    obstacles: dict[str, tuple[float, float, float, float]] = {}
    for i, item in enumerate(data.get("obstacles", [])):
        where = f"{source}: [[obstacles]] #{i + 1}"
        if not isinstance(item, Mapping) or "rect" not in item:
            raise ConfigError(f"{where}: needs rect = [x_min, y_min, x_max, y_max]")
        x0, y0, x1, y1 = _numbers(item["rect"], 4, f"{where}.rect")
        if x1 <= x0 or y1 <= y0:
            raise ConfigError(f"{where}.rect: x_max, y_max must exceed x_min, y_min")
        obstacles[str(item.get("name", f"obstacle {i + 1}"))] = (x0, y0, x1, y1)
    places_table = data.get("places", {})
    if not isinstance(places_table, Mapping):
        raise ConfigError(f"{source}: [places] must be a table of name = [x, y]")
    places = {str(k): _numbers(v, 2, f"{source}: [places].{k}") for k, v in places_table.items()}
    name = head.get("name", "map")
    return SiteMap(
        name=str(name),
        width_m=number("width_m"),
        height_m=number("height_m"),
        resolution_m=number("resolution_m", 0.1),
        robot_radius_m=number("robot_radius_m", 0.3),
        home=_numbers(head.get("home"), 2, f"{source}: [map].home"),  # type: ignore[arg-type]
        obstacles=MappingProxyType(obstacles),
        places=MappingProxyType(places),  # type: ignore[arg-type]
        source=source,
    )


@dataclass(frozen=True, slots=True)
class Route:
    """A path on the map.

    Attributes
    ----------
    waypoints
        From the start to the goal, m: the start, the corners, the goal.
    length_m
        Length along the waypoints, m.
    """

    waypoints: tuple[Point, ...]
    length_m: float

    def point_at(self, distance_m: float) -> tuple[Point, float]:
        """Where the route is after ``distance_m`` along it, and the heading there (rad)."""
        d = max(0.0, distance_m)
        points = self.waypoints
        heading = 0.0
        for a, b in itertools.pairwise(points):
            leg = math.dist(a, b)
            heading = math.atan2(b[1] - a[1], b[0] - a[0])
            if d <= leg:
                f = d / leg if leg > 0 else 1.0
                return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])), heading
            d -= leg
        return points[-1], heading

    def describe(self) -> str:
        """``(1.5, 1.2) -> (3.4, 2.2) -> (3.4, 6.2): 6.3 m``."""
        path = " -> ".join(f"({x:.1f}, {y:.1f})" for x, y in self.waypoints)
        return f"{path}: {self.length_m:.1f} m"


_MOVES = tuple(
    (dx, dy, math.hypot(dx, dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)
)


def _line_free(grid: npt.NDArray[Any], a: tuple[int, int], b: tuple[int, int]) -> bool:
    """Whether the straight segment between two cells' centres crosses no blocked cell."""
    n = max(abs(b[0] - a[0]), abs(b[1] - a[1])) * 2 + 1
    for s in np.linspace(0.0, 1.0, n):
        x = round(a[0] + s * (b[0] - a[0]))
        y = round(a[1] + s * (b[1] - a[1]))
        if grid[x, y]:
            return False
    return True


def plan_route(
    site: SiteMap, start: Point, goal: Point, grid: npt.NDArray[Any] | None = None
) -> Route | None:
    """The shortest route from ``start`` to ``goal`` (m), or ``None`` when none exists.

    A* over the 8-connected free cells of :meth:`SiteMap.grid` (a diagonal step may not cut a
    blocked corner), then the path is shortened to the corners line of sight needs. A start
    inside an inflated obstacle (the robot was pushed) is allowed to leave it.

    Examples
    --------
    >>> site = SiteMap("room", 4.0, 2.0, 0.1, 0.2, (0.5, 1.0),
    ...                {"wall": (1.8, 0.0, 2.2, 1.5)})
    >>> route = plan_route(site, (0.5, 1.0), (3.5, 1.0))
    >>> len(route.waypoints) > 2, round(route.length_m, 1) > 3.0
    (True, True)
    """
    grid = site.grid() if grid is None else grid
    s, g = site.cell(start), site.cell(goal)
    if grid[g]:
        return None
    nx, ny = grid.shape
    open_heap: list[tuple[float, float, tuple[int, int]]] = [(0.0, 0.0, s)]
    came: dict[tuple[int, int], tuple[int, int]] = {}
    cost = {s: 0.0}
    sqrt2 = math.sqrt(2.0)

    def h(c: tuple[int, int]) -> float:
        dx, dy = abs(c[0] - g[0]), abs(c[1] - g[1])
        return (dx + dy) + (sqrt2 - 2.0) * min(dx, dy)

    while open_heap:
        _, c_cost, c = heapq.heappop(open_heap)
        if c == g:
            break
        if c_cost > cost.get(c, math.inf):
            continue
        for dx, dy, step in _MOVES:
            n = (c[0] + dx, c[1] + dy)
            if not (0 <= n[0] < nx and 0 <= n[1] < ny) or grid[n]:
                continue
            if dx and dy and (grid[c[0] + dx, c[1]] or grid[c[0], c[1] + dy]):
                continue
            new = c_cost + step
            if new < cost.get(n, math.inf):
                cost[n], came[n] = new, c
                heapq.heappush(open_heap, (new + h(n), new, n))
    else:
        return None
    cells = [g]
    while cells[-1] != s:
        cells.append(came[cells[-1]])
    cells.reverse()
    corners = [cells[0]]
    i = 0
    while i < len(cells) - 1:
        j = len(cells) - 1
        while j > i + 1 and not _line_free(grid, cells[i], cells[j]):
            j -= 1
        corners.append(cells[j])
        i = j
    points = [tuple(start)] + [site.center(c) for c in corners[1:-1]] + [tuple(goal)]
    length = sum(math.dist(a, b) for a, b in itertools.pairwise(points))
    return Route(tuple(points), length)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class NavigationStatus:
    """Where a guided trip stands.

    Attributes
    ----------
    state
        ``idle`` (never sent), ``moving``, ``arrived``, ``stopped`` or ``failed``.
    location
        The place being driven to (or last driven to).
    pose
        The base's (x, y, heading) on the map, m, m, rad.
    remaining_m
        Distance left along the route, m.
    route
        The route, when one was planned.
    message
        Why it failed or stopped.
    """

    state: str
    location: str | None
    pose: tuple[float, float, float]
    remaining_m: float = 0.0
    route: Route | None = None
    message: str = ""


class SimNavigator:
    """The simulated base on a :class:`SiteMap`: drives routes as the robot's clock advances.

    Parameters
    ----------
    site
        The map (default the bundled ``shop``).
    speed_m_s
        Driving speed, m/s; in (0, 2]. 0.35 m/s is a guiding pace (Pepper's base tops at
        0.55 m/s; people stroll at about 1 m/s and slow down to follow a guide).
    """

    def __init__(self, site: SiteMap | None = None, *, speed_m_s: float = 0.35) -> None:
        if not 0.0 < speed_m_s <= 2.0:
            raise ConfigError(f"SimNavigator speed_m_s={speed_m_s!r} is outside (0, 2] m/s")
        self.site = site if site is not None else load_site_map("shop")
        self.speed_m_s = speed_m_s
        self._grid = self.site.grid()
        self._pose = (*self.site.home, 0.0)
        self._route: Route | None = None
        self._location: str | None = None
        self._start_t = 0.0
        self._state = "idle"
        self._message = ""
        self.trips: list[tuple[float, str, Route]] = []
        """Every trip started: (time, place, route)."""

    def navigate_to(self, location: str, t: float) -> CommandResult:
        """Plan a route from where the base is at ``t`` (s) to ``location`` and start driving."""
        here = self.status(t).pose
        try:
            goal = self.site.place(location)
        except ConfigError as exc:
            self._state, self._message = "failed", str(exc)
            return CommandResult(False, str(exc))
        route = plan_route(self.site, (here[0], here[1]), goal, self._grid)
        if route is None:
            self._state = "failed"
            self._message = f"no route to {location!r} from ({here[0]:.1f}, {here[1]:.1f})"
            return CommandResult(False, self._message)
        self._pose, self._route, self._location = here, route, location
        self._start_t, self._state, self._message = t, "moving", ""
        self.trips.append((t, location, route))
        eta = route.length_m / self.speed_m_s
        return CommandResult(True, f"to {location}: {route.describe()}, about {eta:.0f} s")

    def stop(self, t: float) -> None:
        """Stop where the base is at ``t``."""
        status = self.status(t)
        if status.state == "moving":
            self._pose, self._route, self._state = status.pose, None, "stopped"

    def status(self, t: float) -> NavigationStatus:
        """Where the trip stands at ``t`` (s)."""
        route = self._route
        if self._state != "moving" or route is None:
            return NavigationStatus(
                self._state, self._location, self._pose, 0.0, route, self._message
            )
        travelled = max(0.0, t - self._start_t) * self.speed_m_s
        (x, y), heading = route.point_at(travelled)
        remaining = max(0.0, route.length_m - travelled)
        if remaining <= 1e-9:
            if self._location == HOME:
                heading = 0.0  # back at its post, facing the shop as it started
            self._pose, self._state = (x, y, heading), "arrived"
            return NavigationStatus("arrived", self._location, self._pose, 0.0, route)
        return NavigationStatus("moving", self._location, (x, y, heading), remaining, route)


class NaoqiNavigator:
    """A route driven leg by leg through ``ALNavigation.navigateTo(x, y, theta)``.

    Each leg is sent in FRAME_ROBOT (x forward, y left, m; theta the turn at the end, rad)
    from the pose dead-reckoned so far, so the robot faces along the leg when it arrives.
    Calls are asynchronous (``_async=True``); :meth:`update` sends the next leg when the previous
    one has returned ``True``, and fails the trip when one returns ``False`` (an obstacle the
    robot could not get around) or raises.

    Parameters
    ----------
    site
        The map; the robot is assumed to start at its ``home`` facing +x.
    """

    def __init__(self, site: SiteMap | None = None) -> None:
        self.site = site if site is not None else load_site_map("shop")
        self._grid = self.site.grid()
        self._pose = (*self.site.home, 0.0)
        self._legs: list[Point] = []
        self._route: Route | None = None
        self._location: str | None = None
        self._future: Any = None
        self._leg_target: tuple[float, float, float] | None = None
        self._state = "idle"
        self._message = ""
        self._service: Any = None

    @staticmethod
    def relative(pose: tuple[float, float, float], target: Point) -> tuple[float, float, float]:
        """The FRAME_ROBOT (x, y, theta) that takes the robot at ``pose`` to ``target`` and
        turns it to face along the way.

        Examples
        --------
        >>> [round(v, 3) for v in NaoqiNavigator.relative((1.0, 1.0, math.pi / 2), (1.0, 3.0))]
        [2.0, 0.0, 0.0]
        """
        dx, dy = target[0] - pose[0], target[1] - pose[1]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        x, y = c * dx + s * dy, -s * dx + c * dy
        theta = math.atan2(y, x) if math.hypot(x, y) > 1e-9 else 0.0
        return x, y, theta

    def navigate_to(self, location: str, service: Any) -> CommandResult:
        """Plan the route to ``location`` and send its first leg to ``service``
        (``ALNavigation``)."""
        try:
            goal = self.site.place(location)
        except ConfigError as exc:
            self._state, self._message = "failed", str(exc)
            return CommandResult(False, str(exc))
        route = plan_route(self.site, self._pose[:2], goal, self._grid)
        if route is None:
            self._state, self._message = "failed", f"no route to {location!r}"
            return CommandResult(False, self._message)
        self._service, self._route, self._location = service, route, location
        self._legs = list(route.waypoints[1:])
        self._state, self._message = "moving", ""
        self._send_next()
        return CommandResult(
            self._state != "failed", self._message or f"to {location}: {route.describe()}"
        )

    def _send_next(self) -> None:
        if not self._legs:
            self._state = "arrived"
            return
        target = self._legs.pop(0)
        x, y, theta = self.relative(self._pose, target)
        self._leg_target = (target[0], target[1], self._pose[2] + theta)
        try:
            self._future = self._service.navigateTo(x, y, theta, _async=True)
        except RuntimeError as exc:
            self._state, self._message = "failed", f"navigateTo failed: {exc}"

    def update(self) -> None:
        """Take a finished leg's outcome and send the next one."""
        future = self._future
        if self._state != "moving" or future is None or not future.isFinished():
            return
        self._future = None
        if future.hasError():
            self._state = "failed"
            self._message = f"navigateTo failed: {future.error().splitlines()[0]}"
            return
        if not bool(future.value()):
            self._state, self._message = "failed", "navigateTo returned False (blocked?)"
            return
        assert self._leg_target is not None
        self._pose = self._leg_target
        self._send_next()

    def wait(self, timeout_s: float = 5.0) -> NavigationStatus:
        """Block until the trip ends or ``timeout_s`` passes (tests, scripts)."""
        import time

        deadline = time.monotonic() + timeout_s
        while self._state == "moving" and time.monotonic() < deadline:
            if self._future is not None:
                self._future.wait(int(max(1, 1000 * (deadline - time.monotonic()))))
            self.update()
        return self.status()

    def stop(self, t: float | None = None) -> None:
        """``stopNavigateTo``; the pose stays at the last leg reached (``t`` is unused: the
        signature of :meth:`SimNavigator.stop`)."""
        if self._state == "moving" and self._service is not None:
            try:
                self._service.stopNavigateTo()
            except RuntimeError as exc:
                logger.warning("stopNavigateTo failed: %s", exc)
            self._legs, self._future, self._state = [], None, "stopped"

    def status(self) -> NavigationStatus:
        """Where the trip stands (after :meth:`update`)."""
        self.update()
        remaining = 0.0
        if self._state == "moving":
            points = [self._pose[:2], *self._legs]
            if self._leg_target is not None:
                points = [self._pose[:2], self._leg_target[:2], *self._legs]
            remaining = sum(math.dist(a, b) for a, b in itertools.pairwise(points))
        return NavigationStatus(
            self._state, self._location, self._pose, remaining, self._route, self._message
        )


def route_places(site: SiteMap, names: Sequence[str]) -> list[str]:
    """The names among ``names`` that have no place on ``site`` (for checking a domain)."""
    missing = []
    for name in names:
        try:
            site.place(name)
        except ConfigError:
            missing.append(name)
    return missing
