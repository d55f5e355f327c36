"""A simulated human demonstrating skills with the keyboard remote control.

The human looks at the robot from above (so steers by the geometry, not by the IR readings), sees it a
few tenths of a second late, and can only press a handful of keys: forward, a soft curve left or right,
spin in place, stop. Each skill is a small rule set on what the human sees (how far the wall on the left
is and at what angle, whether something is ahead, where the next gap between cones is). Bang-bang keys,
the reaction delay, hesitation and a motor that lags make the trajectory as jagged as the paper's.

A run is a sequence of `Leg`s: the human does one skill until the robot crosses the next leg's trigger
line, then switches (after a moment's thought). The sample at which each switch happens is the truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lab.simulator.domain import Operator
from lab.simulator.geometry import Arena, cast_rays, nearest, resample_polyline
from lab.simulator.robot import RADIUS_M, Motors, move

SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")

# The keyboard: raw wheel speeds (left, right) per key; 5 raw units is 40 mm/s.
FWD, LEFT, RIGHT, SPIN_L, SPIN_R, STOP = range(6)
KEYS: tuple[tuple[int, int], ...] = ((5, 5), (2, 5), (5, 2), (-3, 3), (3, -3), (0, 0))


def scaled_keys(scale: float) -> tuple[tuple[int, int], ...]:
    """The keyboard of an operator who drives `scale` times as fast (commands stay integers)."""
    return tuple((round(left * scale), round(right * scale)) for left, right in KEYS)


_FRONT_RAYS = np.deg2rad([0.0, 20.0, -20.0, 40.0, -40.0])
_FRONT_RANGE = 0.30
_SIDE_SEEN = 0.09  # a wall farther than this (edge to edge) is not "the wall I'm following"
_LOCAL_REACH = 0.45  # geometry within this box around the robot is all a step can touch or see
_LOCAL_REFRESH = 0.10


@dataclass(frozen=True)
class Human:
    """The habits of one demonstrator, drawn once per run."""

    delay: int  # samples between what happens and what the human reacts to
    switch_delay: int  # extra samples before switching to the next skill
    gap: float  # preferred distance (edge to wall) when following a wall, metres
    tolerance: float  # how far off `gap` the human accepts before correcting
    angle_weight: float  # metres of gap error one radian of heading error counts for
    front_stop: float  # spin when something is this close ahead
    front_slow: float  # start turning away this early when a wall comes up ahead
    react: float  # AVOID: swerve when an obstacle is this close ahead
    hesitation: float  # chance per sample of not yet acting on a needed key change
    pause_rate: float  # chance per sample of a hesitation stop
    lookahead: float  # how far ahead on a planned line the human aims

    @classmethod
    def sample(cls, rng: np.random.Generator, operator: Operator | None = None) -> Human:
        """A demonstrator drawn from `operator`'s ranges (None: the nominal ones)."""
        op = operator or Operator()
        return cls(
            delay=int(rng.integers(*op.delay)),
            switch_delay=int(rng.integers(*op.switch_delay)),
            gap=float(rng.uniform(*op.gap)),
            tolerance=float(rng.uniform(0.004, 0.007)),
            angle_weight=float(rng.uniform(0.025, 0.04)),
            front_stop=float(rng.uniform(0.018, 0.026)),
            front_slow=float(rng.uniform(0.035, 0.05)),
            react=float(rng.uniform(0.035, 0.05)),
            hesitation=float(rng.uniform(*op.hesitation)),
            pause_rate=float(rng.uniform(*op.pause_rate)),
            lookahead=float(rng.uniform(0.06, 0.085)),
        )


@dataclass(frozen=True)
class Leg:
    """One skill of a run and where the human does it.

    `trigger` (px, py, nx, ny): the human switches to this leg once the robot is past the line through p
    with normal n (ignored for the first leg). `path`: the line a SLALOM is driven along (N × 2), or, for
    the other skills, where to head for until the geometry of the skill is in reach (the approach); the
    human starts it from wherever the robot is at the switch. `lane_y`: AVOID on a track running along +x
    drifts back to the line y = lane_y between obstacles; None (open floor) keeps whatever heading.
    `loop`: the SLALOM path is closed and driven round and round.
    """

    skill: str
    trigger: tuple[float, float, float, float] | None = None
    path: np.ndarray | None = None
    lane_y: float | None = None
    loop: bool = False


@dataclass
class _Seen:
    """What the human sees of one pose: gaps (edge to surface) and bearings of the nearest things left and
    right, and the free distance ahead (straight, front-left, front-right)."""

    left_gap: float
    left_bearing: float
    right_gap: float
    right_bearing: float
    front: float
    front_left: float
    front_right: float


@dataclass
class _State:
    """The human's short-term memory within a leg."""

    key: int = FWD
    held: int = 0
    pause: int = 0
    approached: bool = False
    turn_dir: int = 0
    extra: int = 0
    progress: int = 0
    path: np.ndarray | None = None
    straight: int = 0
    spun: bool = False


@dataclass
class Drive:
    """What a drive produced, one row per 0.1 s sample."""

    poses: np.ndarray  # T × 3
    commands: np.ndarray  # T × 2 raw wheel commands (what the keyboard sent, what the log records)
    leg: np.ndarray  # T, index of the active leg
    touched: np.ndarray  # T, bool: the robot was against a surface
    legs: Sequence[Leg] = field(default_factory=tuple)


def drive(
    arena: Arena,
    legs: Sequence[Leg],
    start: tuple[float, float, float],
    n_max: int,
    rng: np.random.Generator,
    goal_line: tuple[float, float, float, float] | None = None,
    human: Human | None = None,
    dt: float = 0.1,
    keys: Sequence[tuple[int, int]] = KEYS,
) -> Drive:
    """Let `human` (None: one drawn from `rng`) drive `legs` from `start` for at most `n_max` samples, or
    until the robot crosses `goal_line`. `rng` draws the motors, the slip and the human's moments.
    `keys`: the wheel commands of FWD, LEFT, RIGHT, SPIN_L, SPIN_R, STOP (`scaled_keys` for another
    operator's speed)."""
    human = human or Human.sample(rng)
    motors = Motors.sample(rng)
    pose = start
    actual = (0.0, 0.0)
    local, center = _local(arena, pose), (pose[0], pose[1])
    seen_log: list[_Seen] = []
    poses, commands, legs_log, touched_log = [], [], [], []
    leg_index, pending, state = 0, -1, _State(path=legs[0].path)
    touched = False
    for t in range(n_max):
        seen_log.append(_see(local, pose))
        lag = max(t - human.delay, 0)
        seen, seen_pose = seen_log[lag], poses[lag] if poses and lag < len(poses) else pose
        if leg_index + 1 < len(legs):
            if pending < 0 and _past(legs[leg_index + 1].trigger, seen_pose):
                pending = t + human.switch_delay
            if 0 <= pending <= t:
                leg_index, pending = leg_index + 1, -1
                state = _State(key=state.key, held=state.held, path=_leg_path(legs[leg_index], pose))
        leg = legs[leg_index]
        wanted = _policy(leg, seen, seen_pose, human, state, rng)
        key = _press(wanted, state, human, rng)
        poses.append(pose)
        commands.append(keys[key])
        legs_log.append(leg_index)
        touched_log.append(touched)
        if goal_line is not None and _past(goal_line, pose):
            break
        actual = _motor_step(actual, keys[key], motors, rng)
        pose, touched = move(local, pose, actual, dt)
        if math.hypot(pose[0] - center[0], pose[1] - center[1]) > _LOCAL_REFRESH:
            local, center = _local(arena, pose), (pose[0], pose[1])
    return Drive(
        poses=np.asarray(poses, dtype=np.float64),
        commands=np.asarray(commands, dtype=np.int64),
        leg=np.asarray(legs_log, dtype=np.int64),
        touched=np.asarray(touched_log, dtype=bool),
        legs=tuple(legs),
    )


def _local(arena: Arena, pose: tuple[float, float, float]) -> Arena:
    x, y = pose[0], pose[1]
    return arena.near(x - _LOCAL_REACH, y - _LOCAL_REACH, x + _LOCAL_REACH, y + _LOCAL_REACH)


def _past(line: tuple[float, float, float, float] | None, pose: tuple[float, float, float]) -> bool:
    if line is None:
        return False
    px, py, nx, ny = line
    return (pose[0] - px) * nx + (pose[1] - py) * ny > 0


def _see(arena: Arena, pose: tuple[float, float, float]) -> _Seen:
    x, y, heading = pose
    dist, px, py = nearest(arena, x, y)
    gap = dist - RADIUS_M
    bearing = np.arctan2(py - y, px - x) - heading
    bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
    deg10, deg170 = math.radians(10), math.radians(170)
    left = (bearing > deg10) & (bearing < deg170)
    right = (bearing < -deg10) & (bearing > -deg170)
    lg, lb = _closest(gap, bearing, left)
    rg, rb = _closest(gap, bearing, right)
    angles = heading + _FRONT_RAYS
    ray, _ = cast_rays(arena, np.full(5, x), np.full(5, y), np.cos(angles), np.sin(angles), _FRONT_RANGE)
    ray = ray - RADIUS_M
    return _Seen(
        lg, lb, rg, rb,
        front=float(min(ray[0], ray[1], ray[2])),
        front_left=float(min(ray[1], ray[3])),
        front_right=float(min(ray[2], ray[4])),
    )  # fmt: skip


def _closest(gap: np.ndarray, bearing: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    if not mask.any():
        return math.inf, 0.0
    idx = np.flatnonzero(mask)
    k = int(idx[np.argmin(gap[idx])])
    return float(gap[k]), float(bearing[k])


def _motor_step(
    actual: tuple[float, float], command: tuple[int, int], motors: Motors, rng: np.random.Generator
) -> tuple[float, float]:
    slip = rng.standard_normal(2) * motors.slip
    left = actual[0] + motors.lag * (command[0] * motors.gain_left - actual[0])
    right = actual[1] + motors.lag * (command[1] * motors.gain_right - actual[1])
    return left * (1.0 + float(slip[0])), right * (1.0 + float(slip[1]))


def _press(wanted: int, state: _State, human: Human, rng: np.random.Generator) -> int:
    """The keyboard layer: keys are held at least a sample, changes are sometimes late, and now and then
    the human stops for a moment (hesitation)."""
    r = rng.random(3)
    if state.pause > 0:
        state.pause -= 1
        return STOP
    if r[0] < human.pause_rate:
        state.pause = int(2 + r[1] * 6)
        return STOP
    if wanted != state.key and state.held >= 1 and r[2] >= human.hesitation:
        state.key, state.held = wanted, 0
    state.held += 1
    return state.key


def _policy(
    leg: Leg, seen: _Seen, pose: tuple[float, float, float], human: Human, state: _State,
    rng: np.random.Generator,
) -> int:  # fmt: skip
    if leg.skill == "FLW":
        return _follow_wall(+1, leg, seen, pose, human, state)
    if leg.skill == "FRW":
        return _follow_wall(-1, leg, seen, pose, human, state)
    if leg.skill == "CORRIDOR":
        return _corridor(leg, seen, pose, human, state)
    if leg.skill == "AVOID":
        return _avoid(leg, seen, pose, human, state, rng)
    if leg.skill == "SLALOM":
        return _slalom(leg, seen, pose, human, state)
    raise ValueError(f"unknown skill {leg.skill!r}")


def _turn(side: int, spin: bool = False) -> int:
    """The key that turns towards `side` (+1 left, -1 right)."""
    if spin:
        return SPIN_L if side > 0 else SPIN_R
    return LEFT if side > 0 else RIGHT


def _follow_wall(side: int, leg: Leg, seen: _Seen, pose, human: Human, state: _State) -> int:
    """Keep the wall on `side` (+1 left, -1 right) at the preferred gap, heading along it."""
    gap, bearing = (seen.left_gap, seen.left_bearing) if side > 0 else (seen.right_gap, -seen.right_bearing)
    if seen.front < human.front_stop:
        return _turn(-side, spin=True)  # a wall ahead (inner corner): turn away on the spot
    if not state.approached and state.path is not None:
        # on a track: get over to the wall first, past whatever else is on that side
        return _pursue(state.path, pose, human, state, loop=False, end_key=_turn(side))
    if gap > _SIDE_SEEN:
        return _turn(side)  # lost the wall (outer corner): curve towards where it was
    if seen.front < human.front_slow:
        return _turn(-side)
    # The gap error is capped, so a wall far off is approached at a moderate angle, not head-on.
    error = min(max(gap - human.gap, -0.02), 0.02) + human.angle_weight * (bearing - math.pi / 2)
    if error > 2.5 * human.tolerance and bearing > math.radians(110):
        return _turn(side, spin=True)  # the wall falls away behind (outer corner): pivot round it
    if error > human.tolerance:
        return _turn(side)
    if error < -human.tolerance:
        return _turn(-side)
    return FWD


def _corridor(leg: Leg, seen: _Seen, pose, human: Human, state: _State) -> int:
    """Stay in the middle between the two walls."""
    if seen.front < human.front_stop:
        return _turn(+1 if seen.front_left > seen.front_right else -1, spin=True)
    if state.path is not None and not state.approached:  # on a track: first line up with the mouth
        return _pursue(state.path, pose, human, state, loop=False)
    left_seen, right_seen = seen.left_gap < _SIDE_SEEN, seen.right_gap < _SIDE_SEEN
    if not (left_seen and right_seen):
        if state.path is not None:  # out of the far end: drive on
            return FWD
        if left_seen:
            return _follow_wall(+1, leg, seen, pose, human, state)
        if right_seen:
            return _follow_wall(-1, leg, seen, pose, human, state)
        return FWD
    state.approached = True
    if seen.front < human.front_slow:
        return _turn(+1 if seen.front_left > seen.front_right else -1)
    error = 0.5 * (seen.left_gap - seen.right_gap) + 0.5 * human.angle_weight * (
        (seen.left_bearing - math.pi / 2) + (seen.right_bearing + math.pi / 2)
    )
    tolerance = 0.6 * human.tolerance
    if error > tolerance:
        return LEFT
    if error < -tolerance:
        return RIGHT
    return FWD


def _avoid(leg: Leg, seen: _Seen, pose, human: Human, state: _State, rng: np.random.Generator) -> int:
    """Drive straight on; when something comes up ahead, curve away from it (spin on the spot if it is
    already close) until the way is clear, turn a little more, then hold the new heading a while."""
    # On open floor the human turns until the whole front is clear; on a track just until the robot
    # no longer points at the obstacle, to pass it and go on along the track.
    ahead = min(seen.front, seen.front_left, seen.front_right) if leg.lane_y is None else seen.front
    if ahead < human.react or (state.turn_dir and ahead < human.react + 0.015):
        if not state.turn_dir:
            state.turn_dir = +1 if seen.front_left > seen.front_right else -1
            state.extra = int(rng.integers(2, 7)) if leg.lane_y is None else int(rng.integers(0, 3))
            state.spun = False
        if leg.lane_y is not None and state.turn_dir * pose[2] > math.radians(80):
            state.turn_dir = -state.turn_dir  # on a track nobody turns back: pass on the other side
        spin = ahead < human.front_stop
        state.spun = state.spun or spin
        return _turn(state.turn_dir, spin=spin)
    if state.turn_dir and state.extra > 0:
        state.extra -= 1
        return _turn(state.turn_dir, spin=state.spun)
    if state.turn_dir:
        # past the obstacle's edge: hold the new heading a while before drifting back to the lane
        state.turn_dir, state.straight = 0, int(rng.integers(8, 20))
    if state.straight > 0:
        state.straight -= 1
    if seen.left_gap < 0.025:
        return RIGHT
    if seen.right_gap < 0.025:
        return LEFT
    if leg.lane_y is not None and state.straight == 0:
        error = _heading_error(pose, (pose[0] + 0.35, leg.lane_y))
        if abs(error) > math.radians(12):
            return _turn(1 if error > 0 else -1)
    return FWD


def _slalom(leg: Leg, seen: _Seen, pose, human: Human, state: _State) -> int:
    """Follow the planned line through the gaps between the cones, around each cone in turn."""
    if seen.front < 0.008:
        return _turn(+1 if seen.front_left > seen.front_right else -1, spin=True)
    if seen.left_gap < 0.009:  # brushing a cone: steer off it first
        return RIGHT
    if seen.right_gap < 0.009:
        return LEFT
    assert state.path is not None
    return _pursue(state.path, pose, human, state, loop=leg.loop)


def _pursue(path: np.ndarray, pose, human: Human, state: _State, loop: bool, end_key: int = FWD) -> int:
    """Aim at the point `lookahead` ahead on `path` (pure pursuit with keys); at the end of an open
    path, mark the approach done and press `end_key`."""
    x, y, _ = pose
    n = len(path)
    window = np.arange(state.progress, state.progress + 40)
    window = window % n if loop else window[window < n]
    if window.size:
        d = np.hypot(path[window, 0] - x, path[window, 1] - y)
        state.progress = int(window[int(np.argmin(d))])
    ahead = np.arange(state.progress, state.progress + 200)
    ahead = ahead % n if loop else ahead[ahead < n]
    d = np.hypot(path[ahead, 0] - x, path[ahead, 1] - y)
    far = np.flatnonzero(d >= human.lookahead)
    if not far.size and not loop:
        state.approached = True
        return end_key
    target = path[ahead[far[0]]] if far.size else path[ahead[-1]]
    error = _heading_error(pose, (float(target[0]), float(target[1])))
    if abs(error) < math.radians(10):
        return FWD
    return _turn(1 if error > 0 else -1, spin=abs(error) > math.radians(60))


def _heading_error(pose, target: tuple[float, float]) -> float:
    x, y, heading = pose
    return math.remainder(math.atan2(target[1] - y, target[0] - x) - heading, 2 * math.pi)


def _leg_path(leg: Leg, pose) -> np.ndarray | None:
    """The line the human has in mind when a leg starts: a planned path begins where the robot is."""
    if leg.path is None or leg.loop:
        return leg.path
    return resample_polyline(np.vstack([[pose[0], pose[1]], leg.path]))
