"""The arenas and tasks: one demonstration per skill, the paper's two test cases, random composite tasks.

All lengths in metres. Arenas are laid out like the paper's "large rectangular box with movable walls
and cones" (section IV, figure 1): a box about a metre across, with wall pieces and cones inside.
"""

from __future__ import annotations

import itertools
import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.results import Segment
from lab.simulator.domain import Domain, Geometry
from lab.simulator.driver import SKILLS, Drive, Human, Leg, drive, scaled_keys
from lab.simulator.geometry import (
    Arena,
    ArenaBuilder,
    chamfer,
    polygon_offset,
    polyline_offset,
    resample_polyline,
)
from lab.simulator.robot import RADIUS_M
from lab.simulator.run import SimulatedRun, TruthReading, segments_from_labels
from lab.simulator.sensors import clean_readings, noisy_readings

RATE_HZ = 10.0
L_DEMONSTRATION_SEED = 1
"""The seed whose switches fall closest to the paper's (0, 14, 21.5, 32, 39 s) with demonstrator 0."""
CONE_RADIUS_M = 0.02
_WALL_SIDE = RADIUS_M + 0.018  # where a wall follower's centre runs, from the wall


# --------------------------------------------------------------------------------------------------
# One demonstration per skill


def simulate_skill_demo(
    skill: str, seed: int, n_samples: int = 4000, demonstrator: int | None = 0, domain: Domain | None = None
) -> SimulatedRun:
    """A human demonstrating one skill for `n_samples` samples at 10 Hz (the paper used about 4000).

    The arena is fixed per skill; the seed draws the motors, the noise and the human's moments.
    `demonstrator` picks the human's habits (None: the seed does), so one person can demonstrate every
    skill, as in the paper. `domain`: the robot, operator and arena family member (None: the nominal one).
    """
    domain = domain or Domain.nominal()
    builders = {
        "FLW": _flw_demo,
        "FRW": _frw_demo,
        "AVOID": _avoid_demo,
        "CORRIDOR": _corridor_demo,
        "SLALOM": _slalom_demo,
    }
    if skill not in builders:
        raise BrecError(f"simulate_skill_demo: unknown skill {skill!r}; the simulator knows {list(SKILLS)}")
    if n_samples < 1:
        raise BrecError(f"simulate_skill_demo: n_samples must be at least 1, got {n_samples}")
    rng = _rng("skill", skill, seed)
    arena, leg, start = builders[skill]()
    result = _drive(domain, arena, [leg], start, n_samples, rng, _human(seed, demonstrator, domain))
    return _finish(f"{skill} demonstration", arena, result, rng, seed, lambda d: [_single_reading(d)], domain)


def _flw_demo() -> tuple[Arena, Leg, tuple[float, float, float]]:
    """A box with two wall pieces sticking in and one cut corner; driven clockwise, wall on the left."""
    outline = [
        (0.0, 0.0), (1.2, 0.0), (1.2, 0.32), (1.06, 0.32), (1.06, 0.52), (1.2, 0.52), (1.2, 0.9),
        (0.62, 0.9), (0.62, 0.76), (0.46, 0.76), (0.46, 0.9), (0.14, 0.9), (0.0, 0.76),
    ]  # fmt: skip
    arena = ArenaBuilder("FLW arena").wall(outline, closed=True).box(0.45, 0.35, 0.7, 0.5).build()
    return arena, Leg("FLW"), (0.6, _WALL_SIDE, math.pi)


def _frw_demo() -> tuple[Arena, Leg, tuple[float, float, float]]:
    """A different box, driven anticlockwise with the wall on the right."""
    outline = [
        (0.0, 0.0), (0.5, 0.0), (0.5, 0.13), (0.68, 0.13), (0.68, 0.0), (1.25, 0.0), (1.25, 0.6),
        (1.1, 0.8), (0.3, 0.8), (0.3, 0.62), (0.0, 0.62),
    ]  # fmt: skip
    arena = ArenaBuilder("FRW arena").wall(outline, closed=True).box(0.55, 0.35, 0.8, 0.45).build()
    return arena, Leg("FRW"), (0.9, _WALL_SIDE, 0.0)


def _avoid_demo() -> tuple[Arena, Leg, tuple[float, float, float]]:
    """Open floor with boxes and round obstacles scattered over it (a fixed layout: a jittered grid)."""
    b = ArenaBuilder("AVOID arena").box(0.0, 0.0, 1.5, 1.2)
    layout = np.random.default_rng(2011)  # fixed: the arena is the same for every seed
    for i, cx in enumerate(np.linspace(0.25, 1.25, 5)):
        for j, cy in enumerate(np.linspace(0.22, 0.98, 4)):
            if (i, j) == (0, 2):
                continue  # the start
            x, y = cx + layout.uniform(-0.06, 0.06), cy + layout.uniform(-0.06, 0.06)
            if layout.random() < 0.5:
                b.cone(x, y, float(layout.uniform(0.02, 0.04)), reflectance=1.0)
            else:
                w, h, a = layout.uniform(0.04, 0.08), layout.uniform(0.04, 0.08), layout.uniform(0, np.pi)
                b.rotated_box(x, y, float(w), float(h), float(a))
    return b.build(), Leg("AVOID"), (0.25, 0.726, 0.3)


def _corridor_demo() -> tuple[Arena, Leg, tuple[float, float, float]]:
    """A closed corridor 9.5 cm wide (the robot is 5.5 cm) round a U-shaped block, cut corners."""
    width = 0.095
    center = chamfer(
        [
            (0.12, 0.12),
            (1.12, 0.12),
            (1.12, 0.78),
            (0.75, 0.78),
            (0.75, 0.45),
            (0.5, 0.45),
            (0.5, 0.78),
            (0.12, 0.78),
        ],
        0.05,
    )
    inner = polygon_offset(center, width / 2)  # anticlockwise centre line: left offset is inside
    outer = polygon_offset(center, -width / 2)
    arena = ArenaBuilder("CORRIDOR arena").wall(outer, closed=True).wall(inner, closed=True).build()
    return arena, Leg("CORRIDOR"), (0.6, 0.12, 0.0)


def _slalom_demo() -> tuple[Arena, Leg, tuple[float, float, float]]:
    """Six cones 20 cm apart in a row, driven round and round: along the row weaving, round the end
    cone, back passing every cone on its other side."""
    cones = [(0.3 + 0.2 * k, 0.35) for k in range(6)]
    b = ArenaBuilder("SLALOM arena").box(0.0, 0.0, 1.6, 0.7)
    for cx, cy in cones:
        b.cone(cx, cy, CONE_RADIUS_M)
    path = slalom_loop(cones, CONE_RADIUS_M)
    return b.build(), Leg("SLALOM", path=path, loop=True), (float(path[0, 0]), float(path[0, 1]), 0.0)


# --------------------------------------------------------------------------------------------------
# The paper's two test cases (section IV, figures 2 and 3)


def simulate_l_demonstration(
    seed: int = L_DEMONSTRATION_SEED, demonstrator: int | None = 0, domain: Domain | None = None
) -> SimulatedRun:
    """The L-demonstration: along a wall on the left, across to a wall on the right round the bend of the
    L, down a narrow corridor, and out along a wall on the left to the goal (paper, figure 2; its truth
    is FLW 0-14 s, FRW 14-21.5 s, CORRIDOR 21.5-32 s, FLW 32-39 s). The arena is laid out so that
    seeds switch within 3 s of those times (half of them within 1.4 s), the default seed within 0.5 s.
    The truth is when this human switched. `demonstrator`, `domain`: see `simulate_skill_demo`.
    """
    domain = domain or Domain.nominal()
    rng = _rng("l_demonstration", seed)
    width = 0.095
    top = 0.16  # the hallway along the first wall is 16 cm wide
    west = 0.55  # the corridor's west wall, and the east face of the block the L bends round
    mouth, exit_y = -0.10, -0.40
    b = ArenaBuilder("L-demonstration arena").box(-0.2, -0.75, 1.0, top)
    b.wall([(-0.2, 0.0), (west, 0.0), (west, exit_y), (-0.2, exit_y)])  # the block inside the L
    east = west + width
    b.wall([(1.0, mouth), (east + 0.02, mouth), (east, mouth - 0.02), (east, exit_y), (1.0, exit_y)])
    arena = b.build(bounds=(-0.2, -0.75, 1.0, top))
    lane = west + width / 2
    legs = [
        Leg("FLW"),
        Leg("FRW", trigger=(0.45, 0.0, 1.0, 0.0), path=np.array([[lane, 0.02], [lane, -0.08]])),
        Leg(
            "CORRIDOR",
            trigger=(0.0, mouth + 0.02, 0.0, -1.0),
            path=np.array([[lane, mouth], [lane, mouth - 0.05]]),
        ),
        Leg("FLW", trigger=(0.0, exit_y + 0.01, 0.0, -1.0)),
    ]
    start = (-0.06, top - _WALL_SIDE, 0.0)
    human = _human(seed, demonstrator, domain)
    result = _drive(domain, arena, legs, start, 600, rng, human, goal_line=(0.785, 0.0, 1.0, 0.0))
    return _finish(
        "L-demonstration", arena, result, rng, seed,
        lambda d: [TruthReading("skills", _leg_segments(d))], domain,
    )  # fmt: skip


def simulate_slalom_demonstration(
    seed: int = 0, demonstrator: int | None = 0, domain: Domain | None = None
) -> SimulatedRun:
    """The Slalom-demonstration: one zigzag through five cones, closer together and staggered unlike the
    SLALOM demo's straight row (paper, figure 3). Two truths: one SLALOM; or FLW while the cone being
    rounded is on the robot's left and FRW while it is on the right. `demonstrator`, `domain`: see
    `simulate_skill_demo`.
    """
    domain = domain or Domain.nominal()
    rng = _rng("slalom_demonstration", seed)
    cones = [(0.30, 0.35), (0.46, 0.385), (0.61, 0.33), (0.775, 0.39), (0.93, 0.345)]
    radius = 0.018
    b = ArenaBuilder("Slalom-demonstration arena").box(0.0, 0.0, 1.25, 0.7)
    for cx, cy in cones:
        b.cone(cx, cy, radius)
    arena = b.build()
    offset = radius + RADIUS_M + 0.017
    line = weave(cones, [1, -1, 1, -1, 1], offset)
    exit_point = [cones[-1][0] + 0.45, cones[-1][1] - offset]
    path = resample_polyline(
        np.vstack([[[0.13, 0.33], [cones[0][0] - 0.1, cones[0][1] - offset]], line, [exit_point]])
    )
    legs = [Leg("SLALOM", path=path)]
    goal = (cones[-1][0] + 0.12, 0.0, 1.0, 0.0)
    human = _human(seed, demonstrator, domain)
    result = _drive(domain, arena, legs, (0.13, 0.33, 0.0), 600, rng, human, goal_line=goal)
    return _finish(
        "Slalom-demonstration", arena, result, rng, seed, lambda d: [
            TruthReading("SLALOM", [Segment(0.0, len(d.poses) / RATE_HZ, "SLALOM", 1.0)]),
            TruthReading("FLW/FRW", cone_side_segments(d.poses, np.asarray(cones))),
        ], domain,
    )  # fmt: skip


def cone_side_segments(poses: np.ndarray, cones: np.ndarray, min_s: float = 1.0) -> list[Segment]:
    """FLW while the nearest cone is on the robot's left, FRW while it is on the right; runs shorter than
    `min_s` (a wobble at a crossing) join the run before them."""
    d = np.hypot(poses[:, None, 0] - cones[None, :, 0], poses[:, None, 1] - cones[None, :, 1])
    c = cones[np.argmin(d, axis=1)]
    cross = np.cos(poses[:, 2]) * (c[:, 1] - poses[:, 1]) - np.sin(poses[:, 2]) * (c[:, 0] - poses[:, 0])
    side = (cross < 0).astype(np.int64)  # 0: left (FLW), 1: right (FRW)
    segments = segments_from_labels(side, ("FLW", "FRW"), RATE_HZ)
    merged: list[Segment] = []
    for seg in segments:
        if merged and (seg.duration_s < min_s or seg.skill == merged[-1].skill):
            merged[-1] = Segment(merged[-1].start_s, seg.end_s, merged[-1].skill, 1.0)
        else:
            merged.append(seg)
    if len(merged) > 1 and merged[0].duration_s < min_s:
        merged[1] = Segment(0.0, merged[1].end_s, merged[1].skill, 1.0)
        merged.pop(0)
    return merged


# --------------------------------------------------------------------------------------------------
# Composite tasks: a track of modules, one per skill


_PROGRESS_M_S = {"FLW": 0.027, "FRW": 0.026, "AVOID": 0.0265, "CORRIDOR": 0.032, "SLALOM": 0.0265}
"""How fast the simulated human gets along the track per skill (measured; the forward key is 40 mm/s),
so that a module of t seconds can be laid out t · progress long."""


def simulate_composite_task(
    skills: Sequence[str],
    seed: int,
    target_samples: int | None = None,
    max_samples: int = 3000,
    demonstrator: int | None = 0,
    domain: Domain | None = None,
) -> SimulatedRun:
    """A never-seen task: a track along +x built from one module per skill, in order.

    FLW: a wall on the left with pieces sticking out; FRW: the same on the right; CORRIDOR: the track
    closes to a narrow corridor (sometimes with a kink); AVOID: open floor with obstacles near the middle;
    SLALOM: a row of cones. The human switches skill when the robot reaches the next module, so the
    transitions (crossing over to the other wall, lining up with a corridor) are part of the next skill,
    as in the paper's L-demonstration. The seed draws the geometry, the human and the noise; the run
    lasts about `target_samples` (drawn in 1850..2400 when None) and never more than `max_samples`.
    Two same skills in a row make one longer module (and one truth segment). `demonstrator`: see
    `simulate_skill_demo`; the default is the person who demonstrated the skills, None a new one per seed.
    `domain`: see `simulate_skill_demo`; its geometry gives the track's dimensions.
    """
    domain = domain or Domain.nominal()
    geo = domain.geometry
    names = [str(k) for k in skills]
    unknown = sorted(set(names) - set(SKILLS))
    if not names or unknown:
        raise BrecError(
            f"simulate_composite_task: skills must be a non-empty sequence of {list(SKILLS)}, got {names}"
        )
    runs = [list(group) for _, group in itertools.groupby(names)]
    merged = [run[0] for run in runs]
    rng = _rng("composite", "-".join(merged), seed)
    target = float(target_samples) if target_samples else float(rng.uniform(1850, 2400))
    width = float(rng.uniform(*geo.track_width))
    weights = rng.uniform(0.75, 1.25, len(merged)) * np.asarray([len(run) for run in runs])
    seconds = target / RATE_HZ * weights / weights.sum()
    b = ArenaBuilder("composite track")
    legs: list[Leg] = []
    x = 0.0
    start_y = 0.0
    for i, (skill, t) in enumerate(zip(merged, seconds, strict=True)):
        length = max(float(t) * _PROGRESS_M_S[skill], 0.5)
        module = _MODULES[skill](b, rng, x, length, width, geo)
        lead = float(rng.uniform(0.0, 0.05))
        trigger = None if i == 0 else (x - lead, 0.0, 1.0, 0.0)
        legs.append(Leg(skill, trigger=trigger, path=module.path, lane_y=module.lane_y))
        if i == 0:
            start_y = module.start_y
        x = module.end_x
    end = x + 0.25
    half = width / 2
    b.wall([(-0.12, -half), (end, -half), (end, half), (-0.12, half)], closed=True)
    arena = b.build(bounds=(-0.12, -half, end, half))
    start = (0.0, start_y, float(rng.normal(0.0, 0.05)))
    goal = (x - 0.02, 0.0, 1.0, 0.0)
    human = _human(seed, demonstrator, domain)
    result = _drive(domain, arena, legs, start, max_samples, rng, human, goal_line=goal)
    return _finish(
        f"composite {'-'.join(names)}",
        arena,
        result,
        rng,
        seed,
        lambda d: [TruthReading("skills", _leg_segments(d))],
        domain,
    )


@dataclass(frozen=True)
class _Module:
    """What a module adds to the track besides its walls: where it ends, where a robot starting in it
    stands (y), and the human's plan for it (see `Leg`)."""

    end_x: float
    start_y: float
    path: np.ndarray | None = None
    lane_y: float | None = None


def _wall_module(side: int):
    """FLW (side +1, wall on the left = the track's +y edge) or FRW (side -1)."""

    def build(
        b: ArenaBuilder, rng: np.random.Generator, x0: float, length: float, width: float, geo: Geometry
    ) -> _Module:
        edge = side * width / 2
        n_bumps = min(int(rng.integers(0, 2) + length // 1.1), int((length - 0.65) // 0.35))
        if n_bumps > 0:
            slots = np.linspace(x0 + 0.35, x0 + length - 0.3, n_bumps + 1)
            for a, c in itertools.pairwise(slots):
                w = float(rng.uniform(0.08, min(0.22, c - a - 0.12)))
                left = float(rng.uniform(a, c - w))
                depth = float(rng.uniform(0.03, 0.08))
                cut = float(rng.uniform(0.0, min(0.03, depth / 2, w / 3)))
                y = edge - side * depth
                b.wall([(left, edge), (left + cut, y), (left + w - cut, y), (left + w, edge)])
        wall_line = edge - side * _WALL_SIDE
        path = np.array([[x0 + 0.2, wall_line - side * 0.01], [x0 + 0.3, wall_line]])
        return _Module(x0 + length, wall_line, path=path)

    return build


def _corridor_module(
    b: ArenaBuilder, rng: np.random.Generator, x0: float, length: float, width: float, geo: Geometry
) -> _Module:
    half = width / 2
    w = float(rng.uniform(*geo.corridor_width))
    approach = 0.55 * width + 0.06
    mouth = x0 + approach
    end = x0 + max(length, approach + 0.35)
    shift = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.04, 0.10)) if rng.random() < 0.6 else 0.0
    margin = w / 2 + 0.035
    yc = float(rng.uniform(-half + margin + max(0.0, -shift), half - margin - max(0.0, shift)))
    run = end - mouth
    if shift:
        kink = mouth + float(rng.uniform(0.12, max(0.13, run - abs(shift) - 0.12)))
        center = [(mouth, yc), (kink, yc), (kink + abs(shift), yc + shift), (end, yc + shift)]
    else:
        center = [(mouth, yc), (end, yc)]
    left, right = polyline_offset(center, w / 2), polyline_offset(center, -w / 2)
    funnel = 0.02
    b.wall([(mouth - funnel, half), (mouth - funnel, left[0][1] + funnel), left[0], *left[1:], (end, half)])
    b.wall(
        [(mouth - funnel, -half), (mouth - funnel, right[0][1] - funnel), right[0], *right[1:], (end, -half)]
    )
    path = np.array([[mouth - 0.1, yc], [mouth + 0.04, yc]])
    return _Module(end, yc, path=path)


def _avoid_module(
    b: ArenaBuilder, rng: np.random.Generator, x0: float, length: float, width: float, geo: Geometry
) -> _Module:
    n = max(1, int((length - 0.5) // geo.obstacle_spacing) + 1)
    size = geo.obstacle_size
    xs = np.linspace(x0 + 0.3, x0 + length - 0.35, n) + rng.uniform(-0.03, 0.03, n)
    sign = float(rng.choice([-1.0, 1.0]))
    for k, cx in enumerate(xs):
        cy = sign * (-1) ** k * float(rng.uniform(0.0, 0.05))
        if rng.random() < 0.5:
            b.cone(float(cx), cy, float(rng.uniform(size[0] / 2, size[1] / 2)), reflectance=1.0)
        else:
            b.rotated_box(
                float(cx),
                cy,
                float(rng.uniform(*size)),
                float(rng.uniform(*size)),
                float(rng.uniform(0, np.pi)),
            )
    return _Module(x0 + length, 0.0, lane_y=0.0)


def _slalom_module(
    b: ArenaBuilder, rng: np.random.Generator, x0: float, length: float, width: float, geo: Geometry
) -> _Module:
    row_y = float(rng.uniform(-0.04, 0.04))
    radius = float(rng.uniform(*geo.cone_radius))
    x, cones = x0 + 0.3, []
    while x < x0 + length - 0.2 or len(cones) < 3:
        cones.append((x, row_y + float(rng.uniform(-0.02, 0.02))))
        x += float(rng.uniform(*geo.cone_spacing))
    for cx, cy in cones:
        b.cone(cx, cy, radius)
    first = int(rng.choice([-1, 1]))
    sides = [first * (-1) ** k for k in range(len(cones))]
    offset = radius + RADIUS_M + float(rng.uniform(0.017, 0.024))
    line = weave(cones, sides, offset)
    lead_in = [cones[0][0] - 0.12, cones[0][1] - sides[0] * offset]
    lead_out = [cones[-1][0] + 0.6, cones[-1][1] - sides[-1] * offset]
    path = resample_polyline(np.vstack([[lead_in], line, [lead_out]]))
    return _Module(cones[-1][0] + 0.17, lead_in[1], path=path)


_MODULES = {
    "FLW": _wall_module(+1),
    "FRW": _wall_module(-1),
    "CORRIDOR": _corridor_module,
    "AVOID": _avoid_module,
    "SLALOM": _slalom_module,
}


# --------------------------------------------------------------------------------------------------
# Slalom lines


def weave(
    cones: Sequence[tuple[float, float]], sides: Sequence[int], offset: float, step: float = 0.005
) -> np.ndarray:
    """A smooth line along +x passing cone k `offset` away on side sides[k]: +1 puts the line below
    the cone (the cone on the robot's left), -1 above it. At each pass the line runs parallel to the
    row; between passes its y follows a half cosine, so it bends round each cone in turn.
    """
    xs = np.asarray([c[0] for c in cones])
    ys = np.asarray([c[1] - s * offset for c, s in zip(cones, sides, strict=True)])
    points = []
    for k in range(len(xs) - 1):
        n = max(int((xs[k + 1] - xs[k]) / step), 2)
        u = np.arange(n) / n
        points.append(
            np.column_stack(
                [xs[k] + u * (xs[k + 1] - xs[k]), ys[k] + (ys[k + 1] - ys[k]) * (1 - np.cos(np.pi * u)) / 2]
            )
        )
    points.append(np.array([[xs[-1], ys[-1]]]))
    return np.vstack(points)


def slalom_loop(cones: Sequence[tuple[float, float]], cone_radius: float) -> np.ndarray:
    """The closed slalom of the SLALOM demo: weave east, round the last cone, weave back west passing each
    cone on the other side, round the first cone."""
    offset = cone_radius + RADIUS_M + 0.022
    n = len(cones)
    sides = [1 if k % 2 == 0 else -1 for k in range(n)]
    east = weave(cones, sides, offset)
    back_sides = [-s for s in sides]
    west = weave(cones, back_sides, offset)[::-1]
    last, first = cones[-1], cones[0]
    arc_end = _arc(last, offset, sides[-1], +1)
    arc_start = _arc(first, offset, back_sides[0], -1)
    return np.vstack([east, arc_end, west, arc_start])


def _arc(
    center: tuple[float, float], radius: float, side: int, direction: int, step: float = 0.005
) -> np.ndarray:
    """Half a circle round `center` from the pass on `side` (+1: below, -1: above) to the opposite pass,
    going round the far side (direction +1: the +x side, -1: the -x side)."""
    start = -math.pi / 2 if side > 0 else math.pi / 2
    sweep = math.pi if (side > 0) == (direction > 0) else -math.pi
    n = max(int(radius * math.pi / step), 4)
    a = start + sweep * (np.arange(1, n) / n)
    return np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)])


# --------------------------------------------------------------------------------------------------
# Shared


def _human(seed: int, demonstrator: int | None, domain: Domain) -> Human:
    return Human.sample(_rng("human", seed if demonstrator is None else demonstrator), domain.operator)


def _drive(
    domain: Domain, arena: Arena, legs: Sequence[Leg], start: tuple[float, float, float], n_max: int,
    rng: np.random.Generator, human: Human, goal_line: tuple[float, float, float, float] | None = None,
) -> Drive:  # fmt: skip
    """`drive` with the domain operator's keyboard."""
    keys = scaled_keys(domain.operator.key_scale)
    return drive(arena, legs, start, n_max, rng, goal_line=goal_line, human=human, keys=keys)


def _rng(*key: object) -> np.random.Generator:
    """A generator per (scenario, seed): adding a scenario never changes another's numbers."""
    digest = zlib.crc32("/".join(str(k) for k in key).encode())
    return np.random.default_rng([digest, *(k for k in key if isinstance(k, int) and k >= 0)])


def _single_reading(d: Drive) -> TruthReading:
    skill = d.legs[0].skill
    return TruthReading("skills", [Segment(0.0, len(d.poses) / RATE_HZ, skill, 1.0)])


def _finish(
    name: str, arena: Arena, d: Drive, rng: np.random.Generator, seed: int, truth, domain: Domain
) -> SimulatedRun:
    """Sensors for the whole trajectory in one pass, the clock, and the truth readings."""
    model = domain.sensors
    ir = noisy_readings(clean_readings(arena, d.poses, model=model), rng, model, RATE_HZ)
    n = len(d.poses)
    return SimulatedRun(
        name=name,
        time_s=np.round(np.arange(n) / RATE_HZ, 3),
        ir=ir,
        wheels=d.commands.astype(np.int64),
        pose=d.poses,
        readings=truth(d),
        arena=arena,
        rate_hz=RATE_HZ,
        seed=seed,
        touched=d.touched,
    )


def _leg_segments(d: Drive) -> list[Segment]:
    names = [leg.skill for leg in d.legs]
    merged = np.asarray([names.index(names[i]) for i in d.leg])  # same skill twice in a row is one segment
    return segments_from_labels(merged, names, RATE_HZ)
