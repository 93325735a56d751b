"""Type stubs for shoal._core, the compiled C++ core (python/bindings.cpp).

tests/test_stubs.py checks that every SchoolParams field is listed here.
"""

from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

BONE_COUNT: int
SNOUT_OFFSET: float
MAX_COUNT: int

Float32Array = npt.NDArray[np.float32]
Int32Array = npt.NDArray[np.int32]
Vec3 = tuple[float, float, float]

def bone_length_fractions() -> list[float]: ...
def simd_path() -> str: ...

class SchoolParams:
    count: int  # number of fish in the school [fish]
    seed: int  # random seed: same seed, same school, bit for bit
    body_length: float  # mean body length, snout to tail tip [m]
    body_length_spread: float  # standard deviation of body length as a fraction of the mean (truncated at 3 sigma) [fraction]
    swimming_number: float  # Nagai's swimming number Sw = U / (f l): body lengths travelled per tail beat; carangiform fish 0.55 - 0.8
    swimming_number_spread: float  # standard deviation of each fish's Sw as a fraction of the mean (truncated at 3 sigma) [fraction]
    min_tail_beat_frequency: float  # lowest tail-beat frequency: a hovering fish still beats this slowly [Hz]
    max_tail_beat_frequency: float  # highest tail-beat frequency (muscle limit, about 25 Hz for a 20 cm fish) [Hz]
    tail_amplitude: float  # peak-to-peak sideways swing of the tail tip at cruise (Bainbridge: about 0.2 L) [L]
    wavelength: float  # body wavelength (carangiform 0.9 - 1.2 L) [L]
    cruise_speed: float  # speed a lone fish settles at: propulsion / drag [L/s]
    min_speed: float  # slowest a fish swims [L/s]
    max_speed: float  # fastest a fish swims (burst about 10 L/s) [L/s]
    drag: float  # viscous drag gamma / m: speed relaxes toward cruise in 1 / drag seconds [1/s]
    alignment: float  # head-axis term beta: rate of turning toward the mean heading of visible neighbours [1/s]
    spacing: float  # a1: spring toward the optimal distance from the nearest neighbour [1/s^2]
    attraction: float  # a2: schooling spring toward the optimal distance, averaged over visible neighbours [1/s^2]
    centring: float  # g: pull toward the school's centre (keeps stragglers from being lost) [1/s^2]
    centring_slack: float  # g is slack within this fraction of the radius the school fills (0: a harmonic pull)
    anchoring: float  # pull toward spawn_center, a fixed home point (a reef, a bait) the school stays round [1/s^2]
    avoidance: float  # collision avoidance: push out of a neighbour's personal space [1/s^2]
    optimal_distance: float  # preferred distance to neighbours (nearest-neighbour distance 0.5 - 1 L) [L]
    collision_distance: float  # personal space: two fish push apart when their body axes come this close [L]
    perception_radius: float  # how far a fish notices its neighbours [L]
    field_of_view: float  # visual field; the rest is a blind sector behind (the lateral line still senses it) [deg]
    max_acceleration: float  # Reynolds' acceleration budget shared by the prioritised steering requests [L/s^2]
    min_turn_radius: float  # tightest routine turn (Webb: 0.1 - 0.2 L) [L]
    max_turn_rate: float  # fastest a fish yaws or pitches [rad/s]
    max_pitch: float  # steepest climb or dive [rad]
    max_bank: float  # largest roll into a turn [rad]
    bank_gain: float  # roll angle per unit yaw rate (rad per rad/s) [s]
    turn_bend: float  # body bend into a turn, 1 = the body lies along its path's curvature
    max_bend: float  # largest total bend of the body into a turn [rad]
    turn_smoothing: float  # time constant of the yaw rate that drives bank and bend [s]
    wander: float  # random heading drift (rotational diffusion) [rad/s^0.5]
    spawn_radius: float  # radius of the sphere the fish start in; 0 = sized for the optimal distance [m]
    heading_spread: float  # initial headings lie within this angle of +X (pi = every direction) [rad]
    boundary_strength: float  # push back from walls, obstacles and the tank [1/s^2]
    boundary_margin: float  # distance from a wall or obstacle where the push starts [L]
    obstacle_lookahead: float  # fish steer round what they would reach within this time [s]
    predator_reaction_distance: float  # distance from a predator's surface at which fish start to flee [L]
    burst_speed: float  # speed a startled fish heads for (Videler & Wardle: about 10 L/s) [L/s]
    flee_rate: float  # how hard a fish turns toward its escape heading [1/s]
    min_approach: float  # no fish comes closer than this to a predator's surface [L]
    goal_strength: float  # weak turn toward the goal (below schooling in priority) [1/s]
    goal_lookahead: float  # how far ahead along a goal path the school aims [L]
    goal_radius: float  # the school has arrived within this distance [L]
    max_substep: float  # longest integration step; longer steps are split [s]
    boundary: str  # 'none', 'box' or 'sphere'
    boundary_center: Vec3  # [m]
    boundary_size: Vec3  # box half-extents, or the sphere's radius first [m]
    spawn_center: Vec3  # [m]
    def __init__(self, *, count: int = ..., seed: int = ..., body_length: float = ..., body_length_spread: float = ..., swimming_number: float = ..., swimming_number_spread: float = ..., min_tail_beat_frequency: float = ..., max_tail_beat_frequency: float = ..., tail_amplitude: float = ..., wavelength: float = ..., cruise_speed: float = ..., min_speed: float = ..., max_speed: float = ..., drag: float = ..., alignment: float = ..., spacing: float = ..., attraction: float = ..., centring: float = ..., centring_slack: float = ..., anchoring: float = ..., avoidance: float = ..., optimal_distance: float = ..., collision_distance: float = ..., perception_radius: float = ..., field_of_view: float = ..., max_acceleration: float = ..., min_turn_radius: float = ..., max_turn_rate: float = ..., max_pitch: float = ..., max_bank: float = ..., bank_gain: float = ..., turn_bend: float = ..., max_bend: float = ..., turn_smoothing: float = ..., wander: float = ..., spawn_radius: float = ..., heading_spread: float = ..., boundary_strength: float = ..., boundary_margin: float = ..., obstacle_lookahead: float = ..., predator_reaction_distance: float = ..., burst_speed: float = ..., flee_rate: float = ..., min_approach: float = ..., goal_strength: float = ..., goal_lookahead: float = ..., goal_radius: float = ..., max_substep: float = ..., boundary: str = ..., boundary_center: Sequence[float] = ..., boundary_size: Sequence[float] = ..., spawn_center: Sequence[float] = ...) -> None: ...
    @staticmethod
    def fields() -> list[dict[str, Any]]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def validate(self) -> None: ...
    def replace(self, **kwargs: Any) -> "SchoolParams": ...

class Obstacles:
    def __init__(self, vertices: Float32Array, triangles: Int32Array) -> None: ...
    @property
    def triangle_count(self) -> int: ...
    @property
    def bounds(self) -> tuple[Vec3, Vec3]: ...
    def contains(self, x: float, y: float, z: float) -> bool: ...
    def first_hit(self, a: Float32Array, b: Float32Array) -> Optional[float]: ...
    def closest_point(self, p: Float32Array, max_distance: float) -> Optional[Float32Array]: ...

class School:
    def __init__(self, params: SchoolParams, threads: int = 0, obstacles: Optional[Obstacles] = None, container: Optional[Obstacles] = None) -> None: ...
    def step(self, dt: float) -> None: ...
    def advance(self, frames: int, fps: float = 24.0) -> None: ...
    @property
    def count(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def substeps(self) -> int: ...
    @property
    def params(self) -> SchoolParams: ...
    @property
    def positions(self) -> Float32Array: ...
    @property
    def velocities(self) -> Float32Array: ...
    @property
    def orientations(self) -> Float32Array: ...
    @property
    def bone_angles(self) -> Float32Array: ...
    @property
    def bone_lengths(self) -> Float32Array: ...
    @property
    def tail_beat_frequency(self) -> Float32Array: ...
    @property
    def body_lengths(self) -> Float32Array: ...
    @property
    def phases(self) -> Float32Array: ...
    @property
    def swimming_numbers(self) -> Float32Array: ...
    @property
    def yaw_rates(self) -> Float32Array: ...
    @property
    def wave_amplitude(self) -> Float32Array: ...
    @property
    def wave_delay(self) -> Float32Array: ...
    def set_state(self, positions: Float32Array, velocities: Float32Array) -> None: ...
    def set_phases(self, phases: Float32Array) -> None: ...
    def set_obstacles(self, obstacles: Optional[Obstacles]) -> None: ...
    def set_container(self, container: Optional[Obstacles]) -> None: ...
    def set_predators(self, positions: Float32Array, velocities: Float32Array, radii: Float32Array) -> None: ...
    def set_goal(self, points: Optional[Float32Array], loop: bool = False) -> None: ...
    def steering(self) -> dict[str, np.ndarray]: ...
    def neighbours(self, i: int, radius: float) -> list[int]: ...

def simulate(params: SchoolParams, frames: int, fps: float = 24.0, warmup: float = 0.0, threads: int = 0,
             obstacles: Optional[Obstacles] = None, container: Optional[Obstacles] = None,
             predator_paths: Optional[Float32Array] = None, predator_radii: Optional[Float32Array] = None,
             goal_points: Optional[Float32Array] = None, goal_loop: bool = False) -> dict[str, Float32Array]: ...
