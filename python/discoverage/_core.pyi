"""Type stubs for the Rust extension ``discoverage._core``."""

from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any, Callable, Literal, TypedDict, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import deprecated

__all__ = [
    "EPS_SENSE",
    "ControlDecision",
    "Controller",
    "Expert",
    "Map",
    "RunResult",
    "Scenario",
    "Simulation",
    "__version__",
    "best_heading",
    "map_generators",
    "maps",
    "objective",
    "objective_derivative",
    "observe",
    "partition",
    "presets",
    "region_contains",
    "run_batch",
    "time_partition",
]

__version__: str
#: Relative tolerance on r² of the disc sensor: a cell centre at exactly r is seen.
EPS_SENSE: float

_ArrayLike = npt.ArrayLike
_EndReason = Literal["complete", "max_iterations", "stalled"]
_HeadingMode = Literal["local", "global"]
_Sensor = Literal["disc", "line-of-sight"]
_Partition = Literal["convex", "geodesic"]
_Paths = Literal["freespace", "known-free"]
_Planner = Literal[
    "discoverage", "nearest-frontier", "utility", "voronoi-frontier", "lloyd", "random-walk"
]

class _CellPaths(TypedDict):
    owners: npt.NDArray[np.int64]
    lengths: npt.NDArray[np.float64]
    waypoints: npt.NDArray[np.float64]

_Density = None | str | dict[str, Any] | npt.ArrayLike

_Robots = npt.ArrayLike | Sequence[_RobotTable]

class _RobotTable(TypedDict, total=False):
    position: Sequence[float]
    heading: float

@final
class Scenario:
    """A complete description of one exploration run: region, density, robots, parameters.

    ``Scenario(region, robots, **keys)`` takes the keys of a scenario file (one schema for
    TOML, ``from_dict``, keywords and ``replace``); every key left out, or given as None,
    takes its default, the paper's (``Scenario.defaults()``). ``region``: corners (k, 2),
    metres. ``robots``: start positions (n, 2), or a list of ``{"position", "heading"}``
    dicts; ``headings`` (n,) replaces every robot's heading. ``density``: "uniform", a dict
    with "kind" ("gaussian_mixture" with "centres", "sigma", "scale"; "grid" with "values"),
    or a (ny, nx) array. A mistake raises ``ParameterError`` naming the key path
    (``"density.sigma"``, ``"robots.position"``) whichever way the scenario came in. The
    second signature of ``Scenario(...)`` and ``replace(...)`` takes keys unpacked from a
    dict (``**changes``), checked when called.
    """

    @overload
    def __new__(
        cls,
        region: _ArrayLike | None = ...,
        robots: _Robots | None = ...,
        *,
        map: str | PathLike[str] | Map | Mapping[str, Any] | None = ...,
        obstacles: Sequence[_ArrayLike] | None = ...,
        sensor: _Sensor | None = ...,
        partition: _Partition | None = ...,
        paths: _Paths | None = ...,
        headings: _ArrayLike | None = ...,
        density: _Density = ...,
        resolution: float | None = ...,
        vision_radius: float | None = ...,
        speed: float | None = ...,
        theta: float | None = ...,
        sigma: float | None = ...,
        heading_mode: _HeadingMode | None = ...,
        neighbourhood: int | None = ...,
        stay_in_cell: bool | None = ...,
        robot_radius: float | None = ...,
        max_iterations: int | None = ...,
        stall_iterations: int | None = ...,
        planner: _Planner | None = ...,
        planner_params: Mapping[str, Mapping[str, float | int]] | None = ...,
        record_overlap: bool | None = ...,
        grid_offset: _ArrayLike | None = ...,
        sensing_rule: Literal["centre", "cell_inside", "cell_touches"] | None = ...,
        name: str | None = ...,
    ) -> Scenario: ...
    @overload
    def __new__(
        cls, region: _ArrayLike | None = ..., robots: _Robots | None = ..., **keys: Any
    ) -> Scenario: ...
    @staticmethod
    def preset(name: str) -> Scenario: ...
    @staticmethod
    def from_toml(path: str | PathLike[str]) -> Scenario: ...
    @staticmethod
    def from_toml_str(text: str) -> Scenario: ...
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Scenario: ...
    @staticmethod
    def defaults() -> dict[str, Any]: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    @overload
    def replace(
        self,
        *,
        region: _ArrayLike | None = ...,
        robots: _Robots = ...,
        map: str | PathLike[str] | Map | Mapping[str, Any] | None = ...,
        obstacles: Sequence[_ArrayLike] | None = ...,
        sensor: _Sensor | None = ...,
        partition: _Partition | None = ...,
        paths: _Paths | None = ...,
        headings: _ArrayLike | None = ...,
        density: _Density = ...,
        resolution: float | None = ...,
        vision_radius: float | None = ...,
        speed: float | None = ...,
        theta: float | None = ...,
        sigma: float | None = ...,
        heading_mode: _HeadingMode | None = ...,
        neighbourhood: int | None = ...,
        stay_in_cell: bool | None = ...,
        robot_radius: float | None = ...,
        max_iterations: int | None = ...,
        stall_iterations: int | None = ...,
        planner: _Planner | None = ...,
        planner_params: Mapping[str, Mapping[str, float | int]] | None = ...,
        record_overlap: bool | None = ...,
        grid_offset: _ArrayLike | None = ...,
        sensing_rule: Literal["centre", "cell_inside", "cell_touches"] | None = ...,
        name: str | None = ...,
    ) -> Scenario: ...
    @overload
    def replace(self, **changes: Any) -> Scenario: ...
    def random_starts(
        self,
        count: int,
        seed: int,
        min_separation: float | None = None,
        heading: float | None = None,
    ) -> Scenario: ...
    def density_at(self, points: _ArrayLike) -> npt.NDArray[np.float64]: ...
    def cell_centres(self) -> npt.NDArray[np.float64]: ...
    def __reduce__(self) -> tuple[Callable[[dict[str, Any]], Scenario], tuple[dict[str, Any]]]: ...
    def __copy__(self) -> Scenario: ...
    def __deepcopy__(self, memo: Any, /) -> Scenario: ...
    def __hash__(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def region(self) -> npt.NDArray[np.float64]: ...
    @property
    def robot_positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def robot_headings(self) -> npt.NDArray[np.float64]: ...
    @property
    def num_robots(self) -> int: ...
    @property
    def density(self) -> dict[str, Any]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def vision_radius(self) -> float: ...
    @property
    def speed(self) -> float: ...
    @property
    def theta(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    @property
    def heading_mode(self) -> _HeadingMode: ...
    @property
    def neighbourhood(self) -> int: ...
    @property
    def stay_in_cell(self) -> bool: ...
    @property
    def robot_radius(self) -> float: ...
    @property
    def max_iterations(self) -> int: ...
    @property
    def stall_iterations(self) -> int: ...
    @property
    def planner(self) -> _Planner: ...
    @property
    def planner_params(self) -> dict[str, dict[str, Any]]: ...
    @property
    def map(self) -> Map | None: ...
    @property
    def obstacles(self) -> list[npt.NDArray[np.float64]] | None: ...
    @property
    def sensor(self) -> _Sensor: ...
    @property
    def partition(self) -> _Partition: ...
    @property
    def paths(self) -> _Paths: ...
    @property
    def record_overlap(self) -> bool: ...
    @property
    def grid_offset(self) -> tuple[float, float]: ...
    @property
    def sensing_rule(self) -> Literal["centre", "cell_inside", "cell_touches"]: ...
    @property
    def grid_shape(self) -> tuple[int, int]: ...
    @property
    def time_optimal_rate(self) -> float: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class RunResult:
    """Arrays indexed by iteration (index 0: the start, after the initial sensing)."""

    @property
    def explored_fraction(self) -> npt.NDArray[np.float64]: ...
    @property
    def explored_cells(self) -> npt.NDArray[np.uint64]: ...
    @property
    def newly_explored(self) -> npt.NDArray[np.uint64]: ...
    @property
    def newly_explored_by_robot(self) -> npt.NDArray[np.uint64]: ...
    @property
    def frontier_cells(self) -> npt.NDArray[np.uint64]: ...
    @property
    def fallback_robots(self) -> npt.NDArray[np.uint64]: ...
    @property
    def min_distance(self) -> npt.NDArray[np.float64]: ...
    @property
    def unemployed_robots(self) -> npt.NDArray[np.uint64]: ...
    @property
    def wall_contacts(self) -> npt.NDArray[np.uint64]: ...
    @property
    def robot_contacts(self) -> npt.NDArray[np.uint64]: ...
    @property
    def decision_seconds(self) -> npt.NDArray[np.float64]: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def headings(self) -> npt.NDArray[np.float64]: ...
    @property
    def revealed_cells(self) -> npt.NDArray[np.uint32]: ...
    @property
    def revealed_at(self) -> npt.NDArray[np.uint64]: ...
    @property
    def iterations(self) -> int: ...
    @property
    def end_reason(self) -> _EndReason | None: ...
    @property
    def cells_in_region(self) -> int: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def summary(self) -> dict[str, Any]: ...
    def __reduce__(self) -> tuple[Callable[[dict[str, Any]], RunResult], tuple[dict[str, Any]]]: ...
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class Simulation:
    """One exploration run of a scenario."""

    def __new__(
        cls,
        scenario: Scenario | str,
        *,
        planner: _Planner | None = None,
    ) -> Simulation: ...
    def step(self) -> _EndReason | None: ...
    def apply(
        self,
        *,
        headings: _ArrayLike | None = None,
        targets: _ArrayLike | None = None,
        to_target: Sequence[bool] | npt.NDArray[np.bool_] | None = None,
    ) -> _EndReason | None: ...
    def run(self, max_steps: int | None = None) -> RunResult: ...
    def result(self) -> RunResult: ...
    def reveal(self, points: _ArrayLike, radius: float | None = None) -> int: ...
    def reveal_cells(self, mask: npt.NDArray[np.bool_]) -> int: ...
    def profile(self, steps: int) -> dict[str, npt.NDArray[np.float64]]: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def iteration(self) -> int: ...
    @property
    def end_reason(self) -> _EndReason | None: ...
    @property
    def done(self) -> bool: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def headings(self) -> npt.NDArray[np.float64]: ...
    @property
    def states(self) -> npt.NDArray[np.uint8]: ...
    @property
    def truth(self) -> npt.NDArray[np.uint8]: ...
    def paths(self) -> _CellPaths: ...
    @property
    def origin(self) -> tuple[float, float]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def voronoi_cells(self) -> list[npt.NDArray[np.float64]]: ...
    @property
    @deprecated("Simulation.cells is renamed Simulation.voronoi_cells")
    def cells(self) -> list[npt.NDArray[np.float64]]: ...
    @property
    def frontier_indices(self) -> npt.NDArray[np.uint32]: ...
    @property
    def frontier(self) -> npt.NDArray[np.float64]: ...
    @property
    def frontier_owners(self) -> npt.NDArray[np.uint32]: ...
    @property
    def frontier_weights(self) -> npt.NDArray[np.float64]: ...
    @property
    def fallback(self) -> npt.NDArray[np.bool_]: ...
    @property
    def explored_fraction(self) -> float: ...
    @property
    def cells_in_region(self) -> int: ...

@final
class ControlDecision:
    """What a Controller decided."""

    @property
    def headings(self) -> npt.NDArray[np.float64]: ...
    @property
    def fallback(self) -> npt.NDArray[np.bool_]: ...
    @property
    def targets(self) -> npt.NDArray[np.float64]: ...
    @property
    def next_positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def voronoi_cells(self) -> list[npt.NDArray[np.float64]]: ...
    @property
    @deprecated("ControlDecision.cells is renamed ControlDecision.voronoi_cells")
    def cells(self) -> list[npt.NDArray[np.float64]]: ...
    @property
    def frontier(self) -> npt.NDArray[np.float64]: ...
    @property
    def frontier_owners(self) -> npt.NDArray[np.uint32]: ...
    @property
    def partition(self) -> Literal["convex", "geodesic"]: ...
    @property
    @deprecated("ControlDecision.cell_model is renamed ControlDecision.partition")
    def cell_model(self) -> Literal["convex", "geodesic"]: ...
    @property
    def times(self) -> dict[str, float]: ...

@final
class Controller:
    """DisCoverage's decision for a robot stack that brings its own occupancy grid."""

    def __new__(
        cls,
        region: _ArrayLike,
        *,
        density: _Density = None,
        theta: float = ...,
        sigma: float = ...,
        speed: float = ...,
        heading_mode: _HeadingMode | None = None,
        neighbourhood: int = ...,
        stay_in_cell: bool | None = None,
        robot_radius: float = ...,
        free_threshold: int = 25,
        occupied_threshold: int = 65,
        partition: Literal["auto", "convex", "geodesic"] | None = None,
        paths: Literal["freespace", "known-free"] | None = None,
    ) -> Controller: ...
    def decide(
        self,
        occupancy: _ArrayLike,
        origin: _ArrayLike,
        resolution: float,
        positions: _ArrayLike,
        headings: _ArrayLike | None = None,
    ) -> ControlDecision: ...
    @property
    def theta(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    @property
    def speed(self) -> float: ...
    @property
    def heading_mode(self) -> _HeadingMode: ...
    @property
    def neighbourhood(self) -> int: ...
    @property
    def stay_in_cell(self) -> bool: ...
    @property
    def robot_radius(self) -> float: ...
    @property
    def free_threshold(self) -> int: ...
    @property
    def occupied_threshold(self) -> int: ...
    @property
    def partition(self) -> Literal["auto", "convex", "geodesic"]: ...
    @property
    @deprecated("Controller.cells is renamed Controller.partition")
    def cells(self) -> Literal["auto", "convex", "geodesic"]: ...
    @property
    def paths(self) -> Literal["freespace", "known-free"]: ...
    @property
    def region(self) -> npt.NDArray[np.float64]: ...
    def __getnewargs_ex__(self) -> tuple[tuple[npt.NDArray[np.float64]], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

def objective(
    position: _ArrayLike,
    headings: _ArrayLike,
    points: _ArrayLike,
    weights: _ArrayLike,
    theta: float = 0.5,
    sigma: float = 2.0,
) -> npt.NDArray[np.float64]: ...
def objective_derivative(
    position: _ArrayLike,
    headings: _ArrayLike,
    points: _ArrayLike,
    weights: _ArrayLike,
    theta: float = 0.5,
    sigma: float = 2.0,
) -> npt.NDArray[np.float64]: ...
def best_heading(
    position: _ArrayLike,
    points: _ArrayLike,
    weights: _ArrayLike,
    previous: float = 0.0,
    theta: float = 0.5,
    sigma: float = 2.0,
    heading_mode: _HeadingMode | None = None,
    *,
    mode: _HeadingMode | None = None,
) -> float: ...
def presets() -> list[tuple[str, str]]: ...
def partition(region: _ArrayLike, positions: _ArrayLike) -> list[npt.NDArray[np.float64]]: ...
def time_partition(
    region: _ArrayLike,
    positions: _ArrayLike,
    repeats: int = 5,
    threads: int | None = None,
) -> list[float]: ...
def run_batch(
    scenarios: Sequence[Scenario],
    threads: int | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> list[RunResult]: ...
def region_contains(region: _ArrayLike, points: _ArrayLike) -> npt.NDArray[np.bool_]: ...

_ImageFormat = Literal["pgm", "png"]
_MapMode = Literal["trinary", "scale", "raw"]

@final
class Map:
    """An occupancy map: free, obstacle and unknown cells with their geometry.

    ``states`` is (ny, nx) uint8, row 0 the lowest y: 0 unknown, 1 free, 2 obstacle.
    ``origin`` is the lower-left corner of cell (0, 0), metres; ``resolution`` the cell side.
    """

    @staticmethod
    def builtin(name: str) -> Map: ...
    @staticmethod
    def from_file(
        path: str | PathLike[str],
        *,
        resolution: float | None = None,
        origin: _ArrayLike | None = None,
        negate: bool = False,
        occupied_thresh: float = 0.65,
        free_thresh: float = 0.196,
        mode: _MapMode = "trinary",
    ) -> Map: ...
    @staticmethod
    def from_array(
        array: _ArrayLike,
        resolution: float,
        origin: _ArrayLike | None = None,
        *,
        free_threshold: int = 25,
        occupied_threshold: int = 65,
    ) -> Map: ...
    @staticmethod
    def from_polygon(
        region: _ArrayLike,
        resolution: float,
        obstacles: Sequence[_ArrayLike] | None = None,
    ) -> Map: ...
    @staticmethod
    def generate(kind: str, seed: int | None = None, **params: float) -> Map: ...
    @property
    def states(self) -> npt.NDArray[np.uint8]: ...
    @property
    def origin(self) -> tuple[float, float]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]: ...
    @property
    def counts(self) -> dict[str, int]: ...
    @property
    def checksum(self) -> int: ...
    def reachable(self, starts: _ArrayLike, connectivity: int = 4) -> npt.NDArray[np.bool_]: ...
    def world_states(
        self, starts: _ArrayLike, connectivity: int = 4
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]: ...
    def downsample(self, factor: int) -> Map: ...
    def encode(self, name: str, image_format: _ImageFormat | None = None) -> dict[str, bytes]: ...
    def to_file(
        self, path: str | PathLike[str], image_format: _ImageFormat | None = None
    ) -> None: ...
    def __eq__(self, other: object, /) -> bool: ...

def maps() -> list[tuple[str, str]]: ...
def map_generators() -> list[tuple[str, str, list[tuple[str, float, str]]]]: ...

# The learning environment's engine calls (rust/src/python/env.rs, docs/env.md).
@final
class Expert:
    def __new__(cls, scenario: Scenario, planner: _Planner) -> Expert: ...
    @property
    def name(self) -> str: ...
    def decide(self, simulation: Simulation) -> dict[str, npt.NDArray[Any]]: ...

def observe(
    simulation: Simulation, window: int, teammates: int, float32: bool = False
) -> dict[str, Any]: ...
