"""The arena: walls as line segments, cones as circles, and the three queries the simulator asks of them.

Walls are thin segments (a polygon is its edges); an obstacle is solid because the robot is never allowed
closer to a segment than its radius, so it cannot get inside. Every query is vectorized over the items.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

Point = tuple[float, float]


@dataclass(frozen=True)
class Arena:
    """Everything the robot can touch or see.

    `segments` is S × 4 (x1, y1, x2, y2) in metres, `circles` C × 3 (cx, cy, r). `reflectance` scales the
    IR echo of each item (segments first, then circles): a round, dark cone reflects less than a white wall.
    `bounds` (xmin, ymin, xmax, ymax) is the box the robot is kept in (the outer walls lie on it).
    """

    segments: np.ndarray
    circles: np.ndarray
    reflectance: np.ndarray
    bounds: tuple[float, float, float, float]
    name: str = ""

    @property
    def n_items(self) -> int:
        return len(self.segments) + len(self.circles)

    def near(self, xmin: float, ymin: float, xmax: float, ymax: float) -> Arena:
        """The items whose bounding boxes touch the given box: the only ones a robot inside it can sense."""
        s = self.segments
        keep_s = (
            (np.minimum(s[:, 0], s[:, 2]) <= xmax)
            & (np.maximum(s[:, 0], s[:, 2]) >= xmin)
            & (np.minimum(s[:, 1], s[:, 3]) <= ymax)
            & (np.maximum(s[:, 1], s[:, 3]) >= ymin)
        )
        c = self.circles
        keep_c = (
            (c[:, 0] - c[:, 2] <= xmax)
            & (c[:, 0] + c[:, 2] >= xmin)
            & (c[:, 1] - c[:, 2] <= ymax)
            & (c[:, 1] + c[:, 2] >= ymin)
        )
        refl = np.concatenate([self.reflectance[: len(s)][keep_s], self.reflectance[len(s) :][keep_c]])
        return Arena(s[keep_s], c[keep_c], refl, self.bounds, self.name)


class ArenaBuilder:
    """Collects walls, boxes and cones, then freezes them into an `Arena`."""

    def __init__(self, name: str = "") -> None:
        self.name = name
        self._segments: list[tuple[float, float, float, float]] = []
        self._seg_refl: list[float] = []
        self._circles: list[tuple[float, float, float]] = []
        self._circle_refl: list[float] = []

    def wall(self, points: Sequence[Point], closed: bool = False, reflectance: float = 1.0) -> ArenaBuilder:
        """A polyline of walls through `points` (closed: back to the first point)."""
        pts = list(points) + ([points[0]] if closed else [])
        for (x1, y1), (x2, y2) in itertools.pairwise(pts):
            if (x1, y1) != (x2, y2):
                self._segments.append((float(x1), float(y1), float(x2), float(y2)))
                self._seg_refl.append(reflectance)
        return self

    def box(self, x0: float, y0: float, x1: float, y1: float, reflectance: float = 1.0) -> ArenaBuilder:
        return self.wall([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], closed=True, reflectance=reflectance)

    def rotated_box(
        self, cx: float, cy: float, width: float, height: float, angle: float, reflectance: float = 1.0
    ) -> ArenaBuilder:
        c, s = np.cos(angle), np.sin(angle)
        corners = [
            (-width / 2, -height / 2),
            (width / 2, -height / 2),
            (width / 2, height / 2),
            (-width / 2, height / 2),
        ]
        pts = [(cx + c * u - s * v, cy + s * u + c * v) for u, v in corners]
        return self.wall(pts, closed=True, reflectance=reflectance)

    def cone(self, cx: float, cy: float, r: float, reflectance: float = 0.8) -> ArenaBuilder:
        self._circles.append((float(cx), float(cy), float(r)))
        self._circle_refl.append(reflectance)
        return self

    def build(self, bounds: tuple[float, float, float, float] | None = None) -> Arena:
        """The arena; without `bounds`, the bounding box of everything added."""
        segments = np.asarray(self._segments, dtype=np.float64).reshape(-1, 4)
        circles = np.asarray(self._circles, dtype=np.float64).reshape(-1, 3)
        if bounds is None:
            xs = np.concatenate(
                [segments[:, 0], segments[:, 2], circles[:, 0] - circles[:, 2], circles[:, 0] + circles[:, 2]]
            )
            ys = np.concatenate(
                [segments[:, 1], segments[:, 3], circles[:, 1] - circles[:, 2], circles[:, 1] + circles[:, 2]]
            )
            bounds = (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))
        refl = np.asarray(self._seg_refl + self._circle_refl, dtype=np.float64)
        return Arena(segments, circles, refl, bounds, self.name)


def nearest(arena: Arena, x: float, y: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per item (segments, then circles): distance from (x, y) to its surface and the nearest point on it.

    For a circle the distance is to its rim (negative inside). Returns (distance, px, py), each of length
    `arena.n_items`.
    """
    s = arena.segments
    ax, ay = s[:, 0], s[:, 1]
    ex, ey = s[:, 2] - ax, s[:, 3] - ay
    length2 = ex * ex + ey * ey
    u = np.clip(((x - ax) * ex + (y - ay) * ey) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    sx, sy = ax + u * ex, ay + u * ey
    ds = np.hypot(x - sx, y - sy)
    c = arena.circles
    dx, dy = x - c[:, 0], y - c[:, 1]
    dc = np.hypot(dx, dy)
    scale = c[:, 2] / np.where(dc > 0, dc, 1.0)
    cx, cy = c[:, 0] + dx * scale, c[:, 1] + dy * scale
    return (
        np.concatenate([ds, dc - c[:, 2]]),
        np.concatenate([sx, cx]),
        np.concatenate([sy, cy]),
    )


def cast_rays(
    arena: Arena, ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, max_range: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance along each ray (origin o, unit direction d) to the first surface, and that surface's
    reflectance. Rays that hit nothing within `max_range` return `max_range` and reflectance 0."""
    n = len(ox)
    best = np.full(n, max_range, dtype=np.float64)
    refl = np.zeros(n, dtype=np.float64)
    s = arena.segments
    if len(s):
        ax, ay = s[None, :, 0], s[None, :, 1]
        ex, ey = s[None, :, 2] - ax, s[None, :, 3] - ay
        rdx, rdy = dx[:, None], dy[:, None]
        wx, wy = ax - ox[:, None], ay - oy[:, None]
        denom = rdx * ey - rdy * ex
        ok = np.abs(denom) > 1e-12
        safe = np.where(ok, denom, 1.0)
        t = (wx * ey - wy * ex) / safe
        u = (wx * rdy - wy * rdx) / safe
        t = np.where(ok & (t >= 0) & (u >= 0) & (u <= 1), t, np.inf)
        j = np.argmin(t, axis=1)
        tmin = t[np.arange(n), j]
        hit = tmin < best
        best = np.where(hit, tmin, best)
        refl = np.where(hit, arena.reflectance[j], refl)
    c = arena.circles
    if len(c):
        fx, fy = ox[:, None] - c[None, :, 0], oy[:, None] - c[None, :, 1]
        b = fx * dx[:, None] + fy * dy[:, None]
        cc = fx * fx + fy * fy - c[None, :, 2] ** 2
        disc = b * b - cc
        root = np.sqrt(np.maximum(disc, 0.0))
        t = np.where(cc <= 0, 0.0, -b - root)  # an origin inside a circle sees it at distance 0
        t = np.where((disc >= 0) & (t >= 0), t, np.inf)
        j = np.argmin(t, axis=1)
        tmin = t[np.arange(n), j]
        hit = tmin < best
        best = np.where(hit, tmin, best)
        refl = np.where(hit, arena.reflectance[len(s) + j], refl)
    return best, refl


def clearance(arena: Arena, x: float, y: float) -> float:
    """The distance from (x, y) to the nearest surface."""
    d, _, _ = nearest(arena, x, y)
    return float(d.min()) if len(d) else float("inf")


def push_out(
    arena: Arena, x: float, y: float, radius: float, iterations: int = 4
) -> tuple[float, float, bool]:
    """Move a disc of `radius` centred at (x, y) out of every surface it overlaps, along the surface normal.

    This is what a wall does to a robot driving into it: the robot slides along it instead of passing
    through. Returns the new centre and whether anything was touched.
    """
    touched = False
    for _ in range(iterations):
        d, px, py = nearest(arena, x, y)
        inside = np.flatnonzero(d < radius)
        if not inside.size:
            break
        touched = True
        k = int(inside[np.argmin(d[inside])])
        nx, ny = x - px[k], y - py[k]
        norm = float(np.hypot(nx, ny))
        if norm < 1e-12:
            break
        if k >= len(
            arena.segments
        ):  # a circle: the distance is to the rim, the normal points from its centre
            cx, cy, _ = arena.circles[k - len(arena.segments)]
            nx, ny = x - cx, y - cy
            norm = float(np.hypot(nx, ny))
        push = radius - float(d[k]) + 1e-6
        x, y = x + nx / norm * push, y + ny / norm * push
    return x, y, touched


def polygon_offset(points: Sequence[Point], distance: float) -> list[Point]:
    """A closed polygon moved `distance` to the left of its direction of travel (mitred corners).

    For a counter-clockwise polygon a positive distance shrinks it. Used to build a corridor's two walls
    from its centre line.
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    out: list[Point] = []
    for i in range(n):
        a, b, c = p[i - 1], p[i], p[(i + 1) % n]
        d1, d2 = _unit(b - a), _unit(c - b)
        n1, n2 = np.array([-d1[1], d1[0]]), np.array([-d2[1], d2[0]])
        # intersection of the two offset lines a + n1·dist + t·d1 and b + n2·dist + s·d2
        p1, p2 = a + n1 * distance, b + n2 * distance
        denom = d1[0] * d2[1] - d1[1] * d2[0]
        if abs(denom) < 1e-12:
            q = b + n1 * distance
        else:
            t = ((p2[0] - p1[0]) * d2[1] - (p2[1] - p1[1]) * d2[0]) / denom
            q = p1 + t * d1
        out.append((float(q[0]), float(q[1])))
    return out


def polyline_offset(points: Sequence[Point], distance: float) -> list[Point]:
    """An open polyline moved `distance` to the left of its direction of travel (mitred inner corners)."""
    p = np.asarray(points, dtype=np.float64)
    dirs = [_unit(p[i + 1] - p[i]) for i in range(len(p) - 1)]
    normals = [np.array([-d[1], d[0]]) for d in dirs]
    out = [tuple(p[0] + normals[0] * distance)]
    for i in range(1, len(p) - 1):
        d1, d2, n1, n2 = dirs[i - 1], dirs[i], normals[i - 1], normals[i]
        p1, p2 = p[i] + n1 * distance, p[i] + n2 * distance
        denom = d1[0] * d2[1] - d1[1] * d2[0]
        if abs(denom) < 1e-12:
            q = p1
        else:
            t = ((p2[0] - p1[0]) * d2[1] - (p2[1] - p1[1]) * d2[0]) / denom
            q = p1 + t * d1
        out.append(tuple(q))
    out.append(tuple(p[-1] + normals[-1] * distance))
    return [(float(x), float(y)) for x, y in out]


def chamfer(points: Sequence[Point], cut: float) -> list[Point]:
    """A closed polygon with every corner cut by `cut` metres along both edges (45° faces at right angles)."""
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    out: list[Point] = []
    for i in range(n):
        a, b, c = p[i - 1], p[i], p[(i + 1) % n]
        out.append(tuple(b + _unit(a - b) * cut))
        out.append(tuple(b + _unit(c - b) * cut))
    return [(float(x), float(y)) for x, y in out]


def path_length(points: Iterable[Point]) -> float:
    p = np.asarray(list(points), dtype=np.float64)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


def _unit(v: np.ndarray) -> np.ndarray:
    norm = float(np.hypot(v[0], v[1]))
    return v / norm if norm > 0 else v


def resample_polyline(points: Sequence[Point] | np.ndarray, step: float = 0.005) -> np.ndarray:
    """The polyline through `points` with a point every `step` metres (the ends kept)."""
    p = np.asarray(points, dtype=np.float64)
    seg = np.hypot(*np.diff(p, axis=0).T)
    keep = np.concatenate([[True], seg > 1e-9])
    p = p[keep]
    if len(p) < 2:
        return p
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    n = max(int(s[-1] / step), 1)
    at = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(at, s, p[:, 0]), np.interp(at, s, p[:, 1])])
