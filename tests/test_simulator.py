"""The Khepera simulator: sensors, walls, the human's keys, determinism, and the truth it reports."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from lab.simulator import (
    SimulatedRun,
    simulate_composite_task,
    simulate_l_demonstration,
    simulate_skill_demo,
    simulate_slalom_demonstration,
)
from lab.simulator.driver import KEYS, SKILLS
from lab.simulator.geometry import ArenaBuilder, cast_rays, nearest, push_out
from lab.simulator.robot import RADIUS_M
from lab.simulator.sensors import SENSOR_MOUNT_RADIUS_M, clean_readings, noisy_readings, response

WALL = ArenaBuilder("one wall").wall([(0.0, -1.0), (0.0, 1.0)]).build()


def facing_wall(gap_m: float) -> np.ndarray:
    """A pose whose front points at the wall x = 0 with `gap_m` between body and wall."""
    return np.array([[-(RADIUS_M + gap_m), 0.0, 0.0]])


def test_ray_cast_hits_the_nearest_segment_and_circle():
    arena = ArenaBuilder().wall([(1.0, -1.0), (1.0, 1.0)]).cone(0.5, 0.0, 0.1).build()
    ox, oy = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.5, 0.0])
    dx, dy = np.array([1.0, 1.0, -1.0]), np.array([0.0, 0.0, 0.0])
    dist, refl = cast_rays(arena, ox, oy, dx, dy, max_range=5.0)
    assert dist.tolist() == pytest.approx(
        [0.4, 1.0, 5.0]
    )  # cone rim first; above the cone the wall; behind nothing
    assert refl.tolist() == pytest.approx([0.8, 1.0, 0.0])


def test_nearest_and_push_out_keep_the_body_outside_surfaces():
    arena = ArenaBuilder().wall([(0.0, 0.0), (1.0, 0.0)]).cone(2.0, 0.0, 0.05).build()
    d, px, py = nearest(arena, 0.5, 0.01)
    assert d.tolist() == pytest.approx([0.01, math.hypot(1.5, 0.01) - 0.05])
    assert (px[0], py[0]) == pytest.approx((0.5, 0.0))
    x, y, touched = push_out(arena, 0.5, 0.01, RADIUS_M)
    assert touched and (x, y) == pytest.approx((0.5, RADIUS_M + 1e-6))
    x, y, touched = push_out(arena, 2.0, 0.06, RADIUS_M)  # inside the cone's reach: out along its radius
    assert touched and math.hypot(x - 2.0, y) == pytest.approx(0.05 + RADIUS_M + 1e-6)


def test_sensors_fire_near_a_wall_and_read_about_zero_far_away():
    contact = clean_readings(WALL, facing_wall(0.0))[0]
    two_cm = clean_readings(WALL, facing_wall(0.02))[0]
    far = clean_readings(WALL, facing_wall(0.10))[0]
    assert contact[2] > 950 and contact[3] > 950  # the two front sensors saturate at contact
    assert 300 < two_cm[2] < 700
    assert far.max() < 1.0
    assert contact[[5, 6, 7]].max() < 1.0  # the right and rear sensors face away from the wall
    # response falls monotonically with distance, from the top of the range to nothing
    d = np.linspace(0.0, 0.1, 50)
    assert np.all(np.diff(response(d)) <= 0) and response(0.0) == 1023 and response(0.1) < 0.1
    # a wall on the left: ir0 (90°) sees it, ir5 (-90°) does not
    left = clean_readings(WALL, np.array([[-(RADIUS_M + 0.015), 0.0, -math.pi / 2]]))[0]
    assert left[0] > 500 and left[5] < 1.0
    noisy = noisy_readings(np.vstack([far] * 200), np.random.default_rng(0))
    assert noisy.dtype.kind == "i" and noisy.min() >= 0 and noisy.max() < 40


def test_sensor_mount_is_inside_the_body():
    assert SENSOR_MOUNT_RADIUS_M < RADIUS_M


def clearance_over(run: SimulatedRun) -> float:
    """The smallest body-to-surface distance over the whole trajectory (negative = inside a wall)."""
    arena, p = run.arena, run.pose
    s, c = arena.segments, arena.circles
    ax, ay = s[None, :, 0], s[None, :, 1]
    ex, ey = s[None, :, 2] - ax, s[None, :, 3] - ay
    x, y = p[:, :1], p[:, 1:2]
    u = np.clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0, 1)
    seg = np.hypot(x - ax - u * ex, y - ay - u * ey).min()
    cone = (np.hypot(x - c[None, :, 0], y - c[None, :, 1]) - c[None, :, 2]).min() if len(c) else np.inf
    return float(min(seg, cone)) - RADIUS_M


@pytest.fixture(scope="module")
def demos() -> dict[str, SimulatedRun]:
    return {skill: simulate_skill_demo(skill, seed=4, n_samples=1200) for skill in SKILLS}


@pytest.fixture(scope="module")
def composite() -> SimulatedRun:
    return simulate_composite_task(["FLW", "FRW", "CORRIDOR", "AVOID", "SLALOM"], seed=11)


def test_robot_never_penetrates_a_wall_or_cone_nor_leaves_the_arena(demos, composite):
    runs = [*demos.values(), composite, simulate_l_demonstration(), simulate_slalom_demonstration()]
    for run in runs:
        assert clearance_over(run) > -1e-5, run.name
        xmin, ymin, xmax, ymax = run.arena.bounds
        assert np.all((run.pose[:, 0] > xmin) & (run.pose[:, 0] < xmax)), run.name
        assert np.all((run.pose[:, 1] > ymin) & (run.pose[:, 1] < ymax)), run.name


def test_demo_wheel_commands_are_few_keyboard_values(demos):
    keys = {tuple(k) for k in KEYS}
    for skill, run in demos.items():
        pairs = {tuple(int(v) for v in row) for row in run.wheels}
        assert pairs <= keys, skill
        assert 3 <= len(pairs) <= len(KEYS), skill
        assert len(np.unique(run.wheels)) <= 6, skill
        assert run.wheels.dtype.kind == "i" and run.ir.dtype.kind == "i"
        # the human corrects all the time: the command changes often (bang-bang), not once in a while
        changes = np.count_nonzero(np.any(np.diff(run.wheels, axis=0) != 0, axis=1))
        assert changes > run.n_samples / 40, skill


def test_each_skill_has_its_own_sensor_signature(demos):
    mean = {skill: run.ir.mean(axis=0) for skill, run in demos.items()}
    assert mean["FLW"][0] > 200 and mean["FLW"][5] < 40  # a wall on the left only
    assert mean["FRW"][5] > 200 and mean["FRW"][0] < 40  # on the right only
    assert mean["CORRIDOR"][0] > 200 and mean["CORRIDOR"][5] > 200  # both
    assert mean["AVOID"][[0, 5]].max() < 100  # open floor
    slalom = demos["SLALOM"].ir
    assert mean["SLALOM"][[0, 5]].min() > 30  # cones on either side, in turn ...
    assert np.count_nonzero((slalom[:, 0] > 300) & (slalom[:, 5] > 300)) < 0.02 * len(
        slalom
    )  # ... never both
    turning = {skill: np.abs(run.wheels[:, 1] - run.wheels[:, 0]).mean() for skill, run in demos.items()}
    assert turning["SLALOM"] > turning["AVOID"]


def test_runs_are_deterministic_per_seed():
    a, b = simulate_skill_demo("CORRIDOR", 5, 300), simulate_skill_demo("CORRIDOR", 5, 300)
    assert (
        np.array_equal(a.ir, b.ir) and np.array_equal(a.wheels, b.wheels) and np.array_equal(a.pose, b.pose)
    )
    c = simulate_skill_demo("CORRIDOR", 6, 300)
    assert not np.array_equal(a.ir, c.ir)
    x = simulate_composite_task(["AVOID", "FLW"], 3, max_samples=300)
    y = simulate_composite_task(["AVOID", "FLW"], 3, max_samples=300)
    z = simulate_composite_task(["AVOID", "FLW"], 4, max_samples=300)
    assert np.array_equal(x.ir, y.ir) and np.array_equal(x.arena.segments, y.arena.segments)
    assert not np.array_equal(x.arena.segments, z.arena.segments)  # new geometry per seed


def assert_truth_covers(run: SimulatedRun) -> None:
    for reading in run.readings:
        segs = reading.segments
        assert segs[0].start_s == 0.0
        assert all(a.end_s == b.start_s for a, b in itertools.pairwise(segs))
        assert segs[-1].end_s == pytest.approx(run.n_samples / run.rate_hz)
        assert all(s.end_s > s.start_s and s.skill in SKILLS for s in segs)


def test_composite_task_does_the_skills_in_order(composite):
    assert [s.skill for s in composite.readings[0].segments] == ["FLW", "FRW", "CORRIDOR", "AVOID", "SLALOM"]
    assert 1500 <= composite.n_samples <= 3000
    assert min(s.duration_s for s in composite.readings[0].segments) > 15
    assert_truth_covers(composite)
    repeated = simulate_composite_task(["FRW", "FRW", "SLALOM"], seed=2)
    assert [s.skill for s in repeated.readings[0].segments] == ["FRW", "SLALOM"]  # one longer FRW module


def test_l_demonstration_matches_the_paper():
    run = simulate_l_demonstration()
    segs = run.readings[0].segments
    assert [s.skill for s in segs] == ["FLW", "FRW", "CORRIDOR", "FLW"]
    bounds = [s.start_s for s in segs] + [segs[-1].end_s]
    assert bounds == pytest.approx([0.0, 14.0, 21.5, 32.0, 39.0], abs=1.0)  # paper, section IV
    assert_truth_covers(run)


def test_slalom_demonstration_has_both_readings():
    run = simulate_slalom_demonstration()
    whole, sides = run.readings
    assert whole.name == "SLALOM" and [s.skill for s in whole.segments] == ["SLALOM"]
    assert sides.name == "FLW/FRW" and [s.skill for s in sides.segments] == [
        "FLW",
        "FRW",
        "FLW",
        "FRW",
        "FLW",
    ]
    assert len(run.arena.circles) == 5
    assert_truth_covers(run)
    # while the cone being rounded is on the left, the left sensor sees it more than the right one
    flw = np.concatenate([np.arange(round(s.start_s * 10), round(s.end_s * 10)) for s in sides.segments[::2]])
    assert run.ir[flw, 0].mean() > 2 * run.ir[flw, 5].mean()


def test_stream_and_truth_follow_the_contracts():
    run = simulate_skill_demo("FLW", 1, 50)
    stream = run.to_stream()
    assert stream.sensor_names == tuple(f"ir{i}" for i in range(8)) and stream.action_names == (
        "left",
        "right",
    )
    assert stream.x.shape == (50, 8) and stream.y.shape == (50, 2) and stream.pose.shape == (50, 3)
    assert stream.rate_hz == pytest.approx(10.0)
    truth = run.truth_dict("FLW.csv")
    assert truth == {
        "log": "FLW.csv",
        "rate_hz": 10.0,
        "readings": [
            {"name": "skills", "segments": [{"start_s": 0.0, "end_s": 5.0, "skill": "FLW", "score": 1.0}]}
        ],
    }


def test_bad_requests_are_clear_errors():
    with pytest.raises(BrecError, match="unknown skill 'FLY'"):
        simulate_skill_demo("FLY", 0)
    with pytest.raises(BrecError, match="non-empty sequence"):
        simulate_composite_task(["FLW", "JUMP"], 0)
    with pytest.raises(BrecError, match="non-empty sequence"):
        simulate_composite_task([], 0)


def test_the_nominal_domain_is_the_sample_robot():
    from lab.simulator.domain import Domain

    default = simulate_skill_demo("FLW", 3, n_samples=200)
    nominal = simulate_skill_demo("FLW", 3, n_samples=200, domain=Domain.nominal())
    assert default.csv_text() == nominal.csv_text()


def test_random_domains_change_the_robot_the_operator_and_the_track():
    from lab.simulator.domain import Domain

    draws = [Domain.sample(np.random.default_rng(seed)) for seed in range(2)]
    assert draws[0] != draws[1] and Domain.nominal() not in draws
    nominal = simulate_skill_demo("FRW", 3, n_samples=300)
    for domain in draws:
        run = simulate_skill_demo("FRW", 3, n_samples=300, domain=domain)
        assert run.ir.dtype.kind == "i" and run.ir.min() >= 0 and run.ir.max() <= 1023
        assert not np.array_equal(run.ir, nominal.ir)
        forward = {(round(5 * domain.operator.key_scale),) * 2}
        assert forward & {tuple(c) for c in run.wheels.tolist()}, "the operator's forward key"
        # the response curve itself is the domain's: at 2 cm it reads what its own model says
        assert response(0.02, model=domain.sensors) != pytest.approx(response(0.02))
    task = simulate_composite_task(["CORRIDOR", "SLALOM"], 5, target_samples=600, domain=draws[0])
    assert task.n_samples > 100 and [s.skill for s in task.readings[0].segments] == ["CORRIDOR", "SLALOM"]


def test_a_domain_takes_only_the_named_parts_of_another():
    from lab.simulator.domain import SENSOR_PARTS, Domain

    base, other = (Domain.sample(np.random.default_rng(seed)) for seed in (4, 5))
    assert base.with_parts_of(other, ()) == base
    assert base.with_parts_of(other, ("sensors", "operator", "geometry")) == other
    mixed = base.with_parts_of(other, ("operator",))
    assert (mixed.operator, mixed.sensors, mixed.geometry) == (other.operator, base.sensors, base.geometry)
    curve = base.with_parts_of(other, ("curve",))
    assert (curve.sensors.d0_m, curve.sensors.shape) == (other.sensors.d0_m, other.sensors.shape)
    for part in set(SENSOR_PARTS) - {"curve"}:
        assert all(getattr(curve.sensors, f) == getattr(base.sensors, f) for f in SENSOR_PARTS[part])
    assert curve.operator == base.operator and curve.geometry == base.geometry
    everything = base.with_parts_of(other, tuple(SENSOR_PARTS))
    assert everything.sensors == other.sensors and everything.operator == base.operator
    with pytest.raises(ValueError, match="not wheels"):
        base.with_parts_of(other, ("wheels",))


def test_a_rangers_own_noise_grows_with_the_distance_and_stays_within_the_range(composite):
    from lab.simulator.ros_units import MAX_RANGE_M, RANGE_NOISE, in_ros_units, with_range_noise

    metres = in_ros_units(composite.to_stream())
    noisy = with_range_noise(metres, np.random.default_rng(5))
    assert noisy.x.shape == metres.x.shape and np.all((noisy.x >= 0) & (noisy.x <= MAX_RANGE_M))
    error = noisy.x - metres.x
    near = (metres.x > 0) & (metres.x < MAX_RANGE_M / 2)
    far = (metres.x > MAX_RANGE_M / 2) & (metres.x < 0.9 * MAX_RANGE_M)  # not clipped at the top
    assert np.std(error[far]) > 1.5 * np.std(error[near])  # a share of the distance, not a fixed width
    share = np.std(error[far] / metres.x[far])
    assert RANGE_NOISE[0] * 0.8 <= share <= RANGE_NOISE[1] * 1.2
    np.testing.assert_array_equal(noisy.y, metres.y)  # the twist is left alone
