"""Skill libraries: training from real CSV files, the file round trip, and refusing tampered files."""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.cli.main import run
from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary, TrainingParams, default_library_path
from brec_inspect.segmentation.quiet import DEFAULT_SIDE_QUIET_TOLERANCE as SIDE_TOLERANCE
from brec_inspect.segmentation.quiet import quiet_frames as scaled_quiet_frames
from brec_inspect.stream import EventStream, resample
from brec_inspect.training import train_skill_library

SAMPLE_SKILLS = Path(__file__).resolve().parents[1] / "sample_logs" / "skills"
FAST = TrainingParams(epochs=3, error_tolerance=0.2)
"""Few epochs; a σ wide enough for these synthetic logs' sensor noise (±3 % of the range per channel)."""


def _write_csv(path: Path, kind: str, n: int, seed: int) -> Path:
    """A Khepera-like log: a wall on one side (high IR there) and the matching wheel speeds."""
    rng = np.random.default_rng(seed)
    ir = rng.integers(0, 60, (n, 8)).astype(float)
    side = slice(0, 2) if kind == "LEFT" else slice(6, 8)
    ir[:, side] += 600 + 200 * np.sin(np.arange(n)[:, None] / 7)
    turn = 3 * np.sin(np.arange(n) / 7) * (1 if kind == "LEFT" else -1)
    wheels = np.column_stack([10 + turn, 10 - turn]) + rng.normal(0, 0.5, (n, 2))
    table = np.column_stack([np.arange(n) / 10.0, ir, wheels])
    header = "time," + ",".join(f"ir{i}" for i in range(8)) + ",left,right"
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.4f")
    return path


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("logs")
    return {
        "left1": _write_csv(d / "left1.csv", "LEFT", 300, 1),
        "left2": _write_csv(d / "left2.csv", "LEFT", 200, 2),
        "right": _write_csv(d / "right.csv", "RIGHT", 300, 3),
        "probe": _write_csv(d / "probe.csv", "RIGHT", 120, 4),
    }


@pytest.fixture(scope="module")
def library(logs) -> SkillLibrary:
    demos = {"LEFT": [load_log(logs["left1"]), load_log(logs["left2"])], "RIGHT": [load_log(logs["right"])]}
    return train_skill_library(demos, FAST)


def _quiet_frames(
    library: SkillLibrary, stream: EventStream, tolerance: float, side_tolerance: float = SIDE_TOLERANCE
) -> np.ndarray | None:
    """The quiet frames of a stream on the library clock, at these tolerances."""
    scaled = library.scale(stream)[0]
    return scaled_quiet_frames(scaled, library.sensor_rest, library.side_mask, tolerance, side_tolerance)


def _probe(logs) -> EventStream:
    return resample(load_log(logs["probe"]), 10.0)


def test_training_records_what_it_learned_from(library, logs):
    assert library.skills == ("LEFT", "RIGHT")
    assert library.sensor_names == tuple(f"ir{i}" for i in range(8))
    assert library.action_names == ("left", "right")
    files = {(skill, Path(f).name): h for skill, f, h in library.training_files}
    assert set(files) == {("LEFT", "left1.csv"), ("LEFT", "left2.csv"), ("RIGHT", "right.csv")}
    assert files[("RIGHT", "right.csv")] == hashlib.sha256(logs["right"].read_bytes()).hexdigest()
    # The scaler spans the raw training range of every channel.
    assert library.scaler.high[0] > 500 and library.scaler.low[0] < 60


def test_scores_are_activity_levels_per_skill(library, logs):
    scores = library.score(_probe(logs))
    assert set(scores) == {"beta", "aann", "s", "context"}
    for levels in scores.values():
        assert levels.shape == (120, 2)
        assert np.all((levels >= 0) & (levels <= 1))
    # The probe is a RIGHT-wall log: the AANN and S-Comparison say so on average even after 3 epochs.
    assert scores["aann"][:, 1].mean() > scores["aann"][:, 0].mean()
    assert scores["s"][:, 1].mean() > scores["s"][:, 0].mean()
    assert set(library.score(_probe(logs), methods=("s",))) == {"s"}


def test_round_trip_gives_the_same_library(library, logs, tmp_path):
    path = tmp_path / "skills.brec"
    library.save(path)
    loaded = SkillLibrary.load(path)
    assert loaded.skills == library.skills
    assert loaded.training_files == library.training_files
    assert loaded.params == library.params
    np.testing.assert_array_equal(loaded.scaler.low, library.scaler.low)
    assert loaded.methods == ("beta", "aann", "s", "context")
    probe = _probe(logs)
    a, b = library.score(probe), loaded.score(probe)
    for method in a:
        np.testing.assert_array_equal(a[method], b[method])
    assert loaded.to_bytes() == library.to_bytes()  # nothing lost, nothing added
    summary = loaded.summary(path)
    assert summary.path == str(path) and summary.skills == library.skills and summary.version


def test_the_shipped_library_saves_back_byte_for_byte(tmp_path):
    """The `.brec` reader and writer agree with the file in the package: read it, write it, same bytes."""
    shipped = default_library_path().read_bytes()
    library = SkillLibrary.load(default_library_path())
    assert library.to_bytes() == shipped
    library.save(tmp_path / "again.brec")
    assert (tmp_path / "again.brec").read_bytes() == shipped


def test_training_is_deterministic_for_a_seed(library, logs):
    demos = {"LEFT": [load_log(logs["left1"]), load_log(logs["left2"])], "RIGHT": [load_log(logs["right"])]}
    again = train_skill_library(demos, FAST)
    assert again.to_bytes() == library.to_bytes()
    other = train_skill_library(demos, TrainingParams(epochs=3, error_tolerance=0.2, seed=1))
    assert not np.array_equal(other.state_arrays()["aann/LEFT/w1"], library.state_arrays()["aann/LEFT/w1"])


def test_channels_are_matched_by_name_and_mismatches_name_both_lists(library, logs):
    probe = _probe(logs)
    order = [7, 6, 5, 4, 3, 2, 1, 0]
    shuffled = EventStream(
        probe.time_s, probe.x[:, order], probe.y[:, ::-1], tuple(probe.sensor_names[i] for i in order),
        probe.action_names[::-1], probe.source,
    )  # fmt: skip
    np.testing.assert_array_equal(library.score(shuffled)["aann"], library.score(probe)["aann"])
    renamed = EventStream(
        probe.time_s, probe.x, probe.y, tuple(f"prox{i}" for i in range(8)), probe.action_names, probe.source
    )
    with pytest.raises(LibraryError) as err:
        library.check_compatible(renamed)
    message = str(err.value)
    assert "prox0" in message and "ir0" in message and "\n" not in message


def test_a_stream_on_another_clock_is_refused(library, logs):
    with pytest.raises(LibraryError, match="resample"):
        library.score(resample(load_log(logs["probe"]), 20.0))


# Tampered files ------------------------------------------------------------------------------------------
def _members(library: SkillLibrary) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(library.to_bytes())) as z:
        return {n: z.read(n) for n in z.namelist()}


def _write_zip(path: Path, members: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return path


def _edit_manifest(library: SkillLibrary, tmp_path: Path, edit) -> Path:
    members = _members(library)
    manifest = json.loads(members["manifest.json"])
    edit(manifest)
    members["manifest.json"] = json.dumps(manifest).encode()
    return _write_zip(tmp_path / "edited.brec", members)


def _with_arrays(library: SkillLibrary, edit) -> dict[str, bytes]:
    """The library's zip members with `edit(arrays)` applied to its .npz (arrays: name -> ndarray)."""
    members = _members(library)
    arrays = dict(np.load(io.BytesIO(members["arrays.npz"])))
    edit(arrays)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # object arrays are stored pickled
    members["arrays.npz"] = buffer.getvalue()
    return members


def _refused(path: Path, *fragments: str) -> str:
    with pytest.raises(LibraryError) as err:
        SkillLibrary.load(path)
    message = str(err.value)
    assert str(path) in message and "\n" not in message
    for fragment in fragments:
        assert fragment in message
    return message


def test_not_a_zip_is_refused(tmp_path):
    path = tmp_path / "notes.brec"
    path.write_text("time,ir0\n0,1\n")
    _refused(path, "not a zip")


def test_a_manifest_that_is_not_json_is_refused(library, tmp_path):
    members = _members(library)
    members["manifest.json"] = b"{not json"
    _refused(_write_zip(tmp_path / "bad.brec", members), "bad manifest")


def test_a_manifest_with_a_wrong_field_is_refused(library, tmp_path):
    _refused(_edit_manifest(library, tmp_path, lambda m: m.pop("skills")), "bad manifest", "skills")
    _refused(_edit_manifest(library, tmp_path, lambda m: m["scaler"]["low"].pop()), "bad manifest", "scaler")
    _refused(
        _edit_manifest(library, tmp_path, lambda m: m["params"].update(hidden="5")), "bad manifest", "hidden"
    )


def test_a_wrong_format_version_is_refused(library, tmp_path):
    _refused(_edit_manifest(library, tmp_path, lambda m: m.update(format_version=99)), "version 99")


def test_a_missing_array_is_refused(library, tmp_path):
    members = _with_arrays(library, lambda arrays: arrays.pop("aann/RIGHT/w2"))
    _refused(_write_zip(tmp_path / "missing.brec", members), "missing array", "aann/RIGHT/w2")


def test_a_pickle_inside_is_refused(library, tmp_path):
    members = _with_arrays(
        library,
        lambda arrays: arrays.update({"s/LEFT/parent": np.array([{"payload": "os.system"}], dtype=object)}),
    )
    _refused(_write_zip(tmp_path / "pickled.brec", members), "s/LEFT/parent", "Python objects")
    extra = {**_members(library), "model.pkl": b"\x80\x04K\x01."}
    _refused(_write_zip(tmp_path / "extra.brec", extra), "model.pkl")


def test_a_misshaped_array_is_refused(library, tmp_path):
    members = _with_arrays(
        library, lambda arrays: arrays.update({"beta/LEFT/w1": np.zeros((3, 5), np.float32)})
    )
    _refused(_write_zip(tmp_path / "shape.brec", members), "beta/LEFT/w1", "shape")


# The command ---------------------------------------------------------------------------------------------
def test_train_command_writes_a_library(logs, tmp_path, capsys):
    out = tmp_path / "cli.brec"
    with pytest.raises(SystemExit) as done:
        run([
            "train", "-o", str(out), f"LEFT={logs['left1']}", f"LEFT={logs['left2']}",
            f"RIGHT={logs['right']}", "--epochs", "2", "--seed", "3", "--error-tolerance", "0.25", "--quiet",
        ])  # fmt: skip
    assert done.value.code in (0, None)
    library = SkillLibrary.load(out)
    assert library.skills == ("LEFT", "RIGHT")
    assert len(library.training_files) == 3
    assert library.params.epochs == 2 and library.params.seed == 3 and library.params.error_tolerance == 0.25
    # Without --side-sensors they are learned from the demonstrations, as train_skill_library learns them.
    demos = {"LEFT": [load_log(logs["left1"]), load_log(logs["left2"])], "RIGHT": [load_log(logs["right"])]}
    assert library.side_sensors == train_skill_library(demos, FAST).side_sensors
    assert "wrote" in capsys.readouterr().err
    for given, expected in (("none", ()), ("ir5, ir0", ("ir0", "ir5")), ("ir7", ("ir7",))):
        with pytest.raises(SystemExit) as done:
            run(["train", "-o", str(out), f"LEFT={logs['left1']}", "--epochs", "1", "--quiet",
                 "--side-sensors", given])  # fmt: skip
        assert done.value.code in (0, None)
        assert SkillLibrary.load(out).side_sensors == expected


def test_train_command_refuses_bad_arguments_in_one_line(logs, tmp_path, capsys):
    for argv in (
        ["train", "-o", str(tmp_path / "x.brec"), str(logs["left1"])],
        ["train", "-o", str(tmp_path / "x.brec"), f"LEFT={tmp_path / 'nope.csv'}"],
        ["train", "-o", str(tmp_path / "x.brec"), f"LEFT={logs['left1']}", "--error-tolerance", "0"],
        ["train", "-o", str(tmp_path / "x.brec"), f"LEFT={logs['left1']}", "--side-sensors", "ir0,sonar"],
        ["train", "-o", str(tmp_path / "x.brec"), f"LEFT={logs['left1']}", "--side-sensors", ","],
    ):
        with pytest.raises(SystemExit) as done:
            run(argv)
        assert done.value.code == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("brec-inspect: error:") and "\n" not in err, err
    assert not (tmp_path / "x.brec").exists()


# The shipped default library -----------------------------------------------------------------------------
def test_the_default_library_loads_and_matches_the_sample_demonstrations():
    path = default_library_path()
    if not path.exists():
        pytest.skip("no default library yet (run `make library`)")
    library = SkillLibrary.load(path)
    assert library.skills == ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
    assert library.channel_names == (*(f"ir{i}" for i in range(8)), "left", "right")
    for skill, file, digest in library.training_files:
        sample = SAMPLE_SKILLS / Path(file).name
        if sample.exists():
            assert hashlib.sha256(sample.read_bytes()).hexdigest() == digest, f"{skill}: run `make library`"
    # The open-floor skills go on for seconds with nothing in sight, the corridor never does.
    hold = dict(zip(library.skills, library.quiet_hold_s, strict=True))
    assert hold["AVOID"] > 3.0 and hold["SLALOM"] > 3.0 and hold["CORRIDOR"] == 0.0


def test_the_default_library_is_what_its_documented_command_writes(tmp_path):
    """`python -m lab.default_library` (`make library`) writes the shipped file: byte for byte on the
    kind of CPU that wrote it. On another, torch's and numpy's kernels round in other places (the
    networks' weights move by up to 5e-4 of their size, Context-Comparison's feature means by 1e-16), so
    the manifest must be the same and every array the same within 2e-3 of its largest value. A setting
    changed without `make library` moves whole arrays, far more than that. Its Context-Comparison is
    the forest, as plain arrays."""
    from lab.default_library import main as write_default_library

    assert write_default_library(["--quiet", "-o", str(tmp_path / "again.brec")]) == 0
    again, shipped = (zipfile.ZipFile(p) for p in (tmp_path / "again.brec", default_library_path()))
    assert again.namelist() == shipped.namelist()
    assert again.read("manifest.json") == shipped.read("manifest.json"), "run `make library`"
    new, old = (np.load(io.BytesIO(z.read("arrays.npz"))) for z in (again, shipped))
    assert sorted(new.files) == sorted(old.files)
    for name in old.files:
        a, b = new[name], old[name]
        assert (a.shape, a.dtype) == (b.shape, b.dtype), name
        scale = max(float(np.max(np.abs(b), initial=0.0)), 1e-12)
        moved = float(np.max(np.abs(a.astype(np.float64) - b), initial=0.0))
        assert moved <= 2e-3 * scale, f"{name}: run `make library`"
    context = SkillLibrary.load(default_library_path()).recognizers["context"]
    assert context.classifier == "forest" and context.forest_ is not None and not context.members_


# Extending a library ---------------------------------------------------------------------------------------
def test_a_library_extended_with_new_skills_scores_the_old_ones_unchanged(library, logs):
    extra = train_skill_library(
        {"RIGHT2": [load_log(logs["right"])]}, library.params, scaler=library.scaler,
        side_sensors=library.side_sensors,
    )  # fmt: skip
    np.testing.assert_array_equal(extra.scaler.low, library.scaler.low)
    both = library.merged(extra)
    assert both.skills == ("LEFT", "RIGHT", "RIGHT2")
    assert len(both.training_files) == 4
    probe = _probe(logs)
    # the merged rest level lies between the two libraries' (`_merged_rest`), so a log aligned to it reads
    # a little differently; read as scaled, the old skills' recognizers score exactly as before
    assert both.rest_alignment == library.rest_alignment is not None
    as_scaled = library.reading_logs_as_scaled()
    both.rest_alignment = None
    old, new = as_scaled.score(probe), both.score(probe)
    # Context-Comparison is one classifier over all of a library's skills: a merged library goes without it
    assert both.methods == ("beta", "aann", "s") and "context" in library.methods
    for method in both.methods:
        np.testing.assert_array_equal(new[method][:, :2], old[method])
    # RIGHT2 was trained on the same file as RIGHT with the same seed-per-skill scheme: same kind of activity.
    assert new["s"][:, 2].mean() > new["s"][:, 0].mean()
    reloaded = SkillLibrary.load(_save(both, logs["probe"].parent / "both.brec"))
    np.testing.assert_array_equal(reloaded.score(probe)["aann"], new["aann"])


def test_only_optional_recognizers_may_be_left_out_of_training(library, logs):
    demos = {"RIGHT2": [load_log(logs["right"])]}
    paper = train_skill_library(
        demos, library.params, scaler=library.scaler, side_sensors=library.side_sensors,
        methods=("beta", "aann", "s"),
    )  # fmt: skip
    assert paper.methods == ("beta", "aann", "s")
    assert library.merged(paper).methods == ("beta", "aann", "s")
    with pytest.raises(BrecError, match="every skill library holds aann; only optional recognizers"):
        SkillLibrary.train(demos, library.params, methods=("beta", "s", "context"))
    with pytest.raises(BrecError, match="unknown recognizer 'x'"):
        SkillLibrary.train(demos, library.params, methods=("beta", "aann", "s", "x"))


def _save(library: SkillLibrary, path: Path) -> Path:
    library.save(path)
    return path


def test_merging_refuses_what_does_not_fit(library, logs):
    with pytest.raises(LibraryError, match="'LEFT' is in both"):
        library.merged(library)
    other = train_skill_library({"X": [load_log(logs["probe"])]}, library.params)
    with pytest.raises(LibraryError, match="scaled differently"):
        library.merged(other)
    slower = train_skill_library(
        {"X": [load_log(logs["probe"])]}, TrainingParams(epochs=3, error_tolerance=0.3),
        scaler=library.scaler,
    )  # fmt: skip
    with pytest.raises(LibraryError, match="error_tolerance"):
        library.merged(slower)


def test_skill_names_that_cannot_be_array_keys_are_refused(logs):
    with pytest.raises(LibraryError, match="slashes"):
        train_skill_library({"wall/left": [load_log(logs["left1"])]}, FAST)


def test_a_member_twice_is_refused(library, tmp_path):
    members = _members(library)
    path = tmp_path / "twice.brec"
    with zipfile.ZipFile(path, "w") as z, pytest.warns(UserWarning):
        for name, data in [*members.items(), ("manifest.json", members["manifest.json"])]:
            z.writestr(name, data)
    _refused(path, "twice")


def test_training_activity_is_each_models_mean_on_each_skills_demos(library, logs, tmp_path):
    # M[i, j] = mean over skill i's training demos (on the library clock, scaled as the recognizers were
    # trained on them: not moved onto the rest level, which only logs read later are) of skill j's activity
    demos = {"LEFT": [logs["left1"], logs["left2"]], "RIGHT": [logs["right"]]}
    as_trained = library.reading_logs_as_scaled()
    for method, matrix in library.training_activity.items():
        assert matrix.shape == (2, 2)
        for i, skill in enumerate(library.skills):
            levels = np.vstack([as_trained.score(resample(load_log(p), 10.0))[method] for p in demos[skill]])
            np.testing.assert_allclose(matrix[i], levels.mean(axis=0))
    reloaded = SkillLibrary.load(_save(library, tmp_path / "lib.brec"))
    for method, matrix in library.training_activity.items():
        np.testing.assert_array_equal(reloaded.training_activity[method], matrix)


def test_merged_training_activity_leaves_the_unmeasured_cross_terms_nan(library, logs):
    extra = train_skill_library(
        {"RIGHT2": [load_log(logs["right"])]}, library.params, scaler=library.scaler,
        side_sensors=library.side_sensors,
    )  # fmt: skip
    matrix = library.merged(extra).training_activity["aann"]
    np.testing.assert_array_equal(matrix[:2, :2], library.training_activity["aann"])
    assert matrix[2, 2] == extra.training_activity["aann"][0, 0]
    assert np.isnan(matrix[:2, 2]).all() and np.isnan(matrix[2, :2]).all()


def test_the_rest_level_is_what_the_sensors_read_most_and_marks_quiet_frames(library, logs, tmp_path):
    """The rest level is each scaled sensor's median over all training samples; a frame is quiet only
    where every sensor is within the tolerance of it."""
    demos = [load_log(logs[k]) for k in ("left1", "left2", "right")]
    scaled = np.vstack([library.scaler.transform(resample(d, 10.0))[0].x for d in demos])
    np.testing.assert_allclose(library.sensor_rest, np.median(scaled, axis=0))
    probe = _probe(logs)
    assert not _quiet_frames(library, probe, 0.05).any()  # the right wall is in sight the whole time
    levels = np.tile(library.sensor_rest, (probe.n_samples, 1))
    levels[::2, 3] += 0.1  # every other frame one sensor sees something
    at_rest = dataclasses.replace(probe, x=library.scaler.raw_values(levels))
    quiet = _quiet_frames(library, at_rest, 0.05)
    assert quiet.shape == (probe.n_samples,)
    assert quiet[1::2].all() and not quiet[::2].any()
    assert _quiet_frames(library, at_rest, 0.0) is None  # tolerance 0: quiet frames off
    loaded = SkillLibrary.load(_save(library, tmp_path / "rest.brec"))
    np.testing.assert_array_equal(loaded.sensor_rest, library.sensor_rest)


def test_the_recognizers_train_alone_and_the_training_step_adds_the_quiet_statistics(library, logs):
    """`SkillLibrary.train` fits the recognizers only (models do not import segmentation); the training
    step stores what the segmentation computes from the same scaled demonstrations."""
    demos = {"LEFT": [load_log(logs["left1"]), load_log(logs["left2"])], "RIGHT": [load_log(logs["right"])]}
    bare = SkillLibrary.train(demos, FAST, side_sensors=library.side_sensors)
    assert bare.sensor_rest is None and bare.quiet_hold_s is None
    assert bare.state_arrays().keys() == library.state_arrays().keys()
    for name, array in bare.state_arrays().items():
        np.testing.assert_array_equal(array, library.state_arrays()[name])
    assert library.sensor_rest is not None and library.quiet_hold_s is not None


def test_a_library_without_a_rest_level_loads_and_has_no_quiet_frames(library, logs, tmp_path):
    members = _with_arrays(library, lambda arrays: arrays.pop("rest/sensors"))
    manifest = json.loads(members["manifest.json"])
    manifest["arrays"].remove("rest/sensors")
    manifest.pop("sight_alignment", None)  # written after the rest level, and read from it
    members["manifest.json"] = json.dumps(manifest).encode()
    old = SkillLibrary.load(_write_zip(tmp_path / "old.brec", members))
    assert old.sensor_rest is None and _quiet_frames(old, _probe(logs), 0.02) is None


def test_a_bad_rest_level_is_refused(library, tmp_path):
    for bad, fragment in ((np.zeros(3), "shape"), (np.full(8, 2.0), "outside [0, 1]")):
        members = _with_arrays(library, lambda arrays, bad=bad: arrays.update({"rest/sensors": bad}))
        _refused(_write_zip(tmp_path / "rest.brec", members), "rest/sensors", fragment)


def test_merged_libraries_keep_a_rest_level(library, logs):
    extra = train_skill_library(
        {"RIGHT2": [load_log(logs["right"])]}, library.params, scaler=library.scaler,
        side_sensors=library.side_sensors,
    )  # fmt: skip
    both = library.merged(extra)
    assert both.sensor_rest is not None
    assert both.rest_alignment == library.rest_alignment is not None  # both read logs aligned
    low = np.minimum(library.sensor_rest, extra.sensor_rest)
    high = np.maximum(library.sensor_rest, extra.sensor_rest)
    assert np.all((low - 1e-12 <= both.sensor_rest) & (both.sensor_rest <= high + 1e-12))


def test_each_skill_holds_quiet_runs_as_long_as_its_demonstrations_do(library, logs, tmp_path):
    from brec_inspect.segmentation.quiet import DEFAULT_QUIET_TOLERANCE as TOL
    from brec_inspect.segmentation.quiet import DEFAULT_SIDE_QUIET_TOLERANCE as SIDE_TOL
    from brec_inspect.segmentation.quiet import NOISE_WIDTH, hold_seconds

    demos = {"LEFT": ("left1", "left2"), "RIGHT": ("right",)}
    # The side sensors' tolerance, the others', widened to each sensor's own noise band.
    limits = np.maximum(np.where(library.side_mask, SIDE_TOL, TOL), NOISE_WIDTH * library.sensor_noise)
    as_trained = library.reading_logs_as_scaled()  # training measured the demonstrations as scaled
    for skill, hold in zip(library.skills, library.quiet_hold_s, strict=True):
        masks = [
            np.all(
                np.abs(as_trained.scale(resample(load_log(logs[k]), 10.0))[0].x - library.sensor_rest)
                <= limits,
                axis=1,
            )
            for k in demos[skill]
        ]
        assert hold == pytest.approx(hold_seconds(masks, 10.0))
    loaded = SkillLibrary.load(_save(library, tmp_path / "hold.brec"))
    assert loaded.quiet_hold_s == library.quiet_hold_s
    extra = train_skill_library(
        {"RIGHT2": [load_log(logs["right"])]}, library.params, scaler=library.scaler,
        side_sensors=library.side_sensors,
    )  # fmt: skip
    assert library.merged(extra).quiet_hold_s == library.quiet_hold_s + extra.quiet_hold_s


def _at_rest_but(library: SkillLibrary, logs, bumps: dict[int, float]) -> EventStream:
    """The probe with every sensor at its rest level, except on even frames, where sensor i reads
    bumps[i] (scaled units) above it."""
    probe = _probe(logs)
    levels = np.tile(library.sensor_rest, (probe.n_samples, 1))
    for i, bump in bumps.items():
        levels[::2, i] += bump
    return dataclasses.replace(probe, x=library.scaler.raw_values(levels))


def test_side_sensors_may_see_a_faint_wall_on_quiet_frames(logs, tmp_path):
    """The Khepera's ir0 and ir5 look sideways: a faint wall beside the robot (0.05 above rest) leaves a
    frame quiet at the default side tolerance (0.06); the same reading on a front sensor does not."""
    demos = {"LEFT": [load_log(logs["left1"]), load_log(logs["left2"])], "RIGHT": [load_log(logs["right"])]}
    library = train_skill_library(demos, FAST, side_sensors=("ir5", "ir0"))
    assert library.side_sensors == ("ir0", "ir5")  # in channel order
    library.sensor_noise = np.zeros(len(library.sensor_names))  # the tolerances alone, no noise band
    side_wall = _at_rest_but(library, logs, {5: 0.05})
    assert _quiet_frames(library, side_wall, 0.03).all()
    assert not _quiet_frames(library, side_wall, 0.03, side_tolerance=0.03)[::2].any()
    front = _quiet_frames(library, _at_rest_but(library, logs, {3: 0.05}), 0.03)
    assert front[1::2].all() and not front[::2].any()
    from brec_inspect.analysis import quiet_frames
    from brec_inspect.segmentation import SegmentationParams

    assert quiet_frames(side_wall, library).all()  # what `analyse` uses: the segmentation's tolerances
    assert not quiet_frames(side_wall, library, SegmentationParams(side_quiet_tolerance=0.03))[::2].any()
    loaded = SkillLibrary.load(_save(library, tmp_path / "side.brec"))
    assert loaded.side_sensors == ("ir0", "ir5")
    demos = {"LEFT": [load_log(logs["left1"])], "RIGHT": [load_log(logs["right"])]}
    none = train_skill_library(demos, FAST, side_sensors=())
    none.sensor_noise = None
    assert none.side_sensors == () and "rest/side" not in none.state_arrays() | dict.fromkeys(
        json.loads(_members(none)["manifest.json"])["arrays"]
    )
    assert not _quiet_frames(none, side_wall, 0.03)[::2].any()
    assert SkillLibrary.load(_save(none, tmp_path / "none.brec")).side_sensors == ()
    with pytest.raises(LibraryError, match=r"side sensors \['ir9'\] are not sensor channels .*'ir0'"):
        train_skill_library(demos, FAST, side_sensors=("ir9",))
    extra = train_skill_library(
        {"RIGHT2": [load_log(logs["right"])]},
        FAST,
        scaler=library.scaler,
        side_sensors=("ir0",),
    )
    with pytest.raises(LibraryError, match="different side sensors"):
        library.merged(extra)


def test_a_bad_side_sensor_array_is_refused(library, tmp_path):
    for bad, fragment in ((np.ones(3, dtype=np.uint8), "shape"), (np.full(8, 2, dtype=np.uint8), "0 or 1")):
        members = _with_arrays(library, lambda arrays, bad=bad: arrays.update({"rest/side": bad}))
        _refused(_write_zip(tmp_path / "side.brec", members), "rest/side", fragment)


def test_a_missing_or_bad_hold_array(library, tmp_path):
    members = _with_arrays(library, lambda arrays: arrays.pop("rest/hold_s"))
    manifest = json.loads(members["manifest.json"])
    manifest["arrays"].remove("rest/hold_s")
    members["manifest.json"] = json.dumps(manifest).encode()
    assert SkillLibrary.load(_write_zip(tmp_path / "old.brec", members)).quiet_hold_s is None
    for bad, fragment in ((np.zeros(5), "shape"), (np.array([-1.0, 1.0]), "≥ 0 s")):
        members = _with_arrays(library, lambda arrays, bad=bad: arrays.update({"rest/hold_s": bad}))
        _refused(_write_zip(tmp_path / "hold.brec", members), "rest/hold_s", fragment)


def _as_older_file(library: SkillLibrary, path: Path) -> Path:
    """The library as a file written before the quantile scaler, Context-Comparison and the rest, sight
    and pace alignments: min–max scaler, three recognizers, logs read as scaled (the same manifest and
    arrays, less what is new)."""
    with zipfile.ZipFile(io.BytesIO(library.to_bytes())) as z:
        manifest = json.loads(z.read("manifest.json"))
        with np.load(io.BytesIO(z.read("arrays.npz")), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    new = [k for k in arrays if k.startswith("context/") or k in ("scaler/knots", "calibration/context")]
    for k in new:
        del arrays[k]
    manifest["arrays"] = sorted(arrays)
    del manifest["recognizers"]["context"], manifest["scaler"]["kind"], manifest["rest_alignment"]
    manifest.pop("sight_alignment", None)
    manifest.pop("pace_alignment", None)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("manifest.json", json.dumps(manifest))
        z.writestr("arrays.npz", buffer.getvalue())
    return path


def test_a_quantile_scaled_library_round_trips(library, logs, tmp_path):
    demos = {"LEFT": [load_log(logs["left1"])], "RIGHT": [load_log(logs["right"])]}
    quantile = SkillLibrary.train(demos, library.params, quantile_scaling=True)
    assert quantile.scaler.is_quantile
    loaded = SkillLibrary.load(_save(quantile, tmp_path / "quantile.brec"))
    np.testing.assert_array_equal(loaded.scaler.knots, quantile.scaler.knots)
    probe = _probe(logs)
    for method, levels in quantile.score(probe).items():
        np.testing.assert_array_equal(loaded.score(probe)[method], levels)
    assert loaded.to_bytes() == quantile.to_bytes()


def test_an_older_library_still_loads_and_scores_as_it_was_trained(library, logs, tmp_path):
    older = SkillLibrary.load(_as_older_file(library, tmp_path / "older.brec"))
    assert older.methods == ("beta", "aann", "s") and not older.scaler.is_quantile
    scores = older.score(_probe(logs))
    assert set(scores) == {"beta", "aann", "s"}
    # min–max of the training range, as such a file was trained with
    scaled = older.scale(_probe(logs))[0]
    span = older.scaler.high - older.scaler.low
    expected = np.clip((_probe(logs).events - older.scaler.low) / np.where(span > 0, span, 1), 0, 1)
    np.testing.assert_allclose(scaled.events, expected)


def test_a_library_written_before_the_sight_features_loads_and_scores_as_it_was_trained(
    library, logs, tmp_path
):
    from brec_inspect.models.context import ContextComparison

    demos = {"LEFT": [load_log(logs["left1"])], "RIGHT": [load_log(logs["right"])]}
    trained = SkillLibrary.train(demos, library.params)
    assert trained.recognizers["context"].sight_levels  # the default has them
    scaled = {k: [trained.prepared(s) for s in v] for k, v in demos.items()}
    before = ContextComparison(epochs=3, copies=1, sight_levels=(), coupling_level=None).fit(scaled)
    trained.recognizers["context"] = before
    path = _save(trained, tmp_path / "before_sight.brec")
    with zipfile.ZipFile(path) as z, np.load(io.BytesIO(z.read("arrays.npz")), allow_pickle=False) as npz:
        assert not any(k in npz.files for k in ("context/sight_levels", "context/sensor_rest"))
    loaded = SkillLibrary.load(path)
    assert loaded.recognizers["context"].sight_levels == ()
    probe = _probe(logs)
    np.testing.assert_array_equal(loaded.score(probe)["context"], trained.score(probe)["context"])


def test_a_library_written_before_per_sensor_tolerances_loads_and_matches_with_one_sigma(
    library, logs, tmp_path
):
    import copy

    from brec_inspect.models.s_comparison import SComparison

    def without_tolerances(arrays: dict) -> None:
        for name in [k for k in arrays if k.endswith("/tolerances")]:
            del arrays[name]

    members = _with_arrays(library, without_tolerances)
    manifest = json.loads(members["manifest.json"])
    kept = [k for k in manifest["arrays"] if not k.endswith("/tolerances")]
    assert len(kept) < len(manifest["arrays"])  # the library held them
    manifest["arrays"] = kept
    members["manifest.json"] = json.dumps(manifest).encode()
    loaded = SkillLibrary.load(_write_zip(tmp_path / "before_tolerances.brec", members))
    assert all(lib.tolerance is None for lib in loaded.recognizers["s"].libraries_)
    # it matches the same patterns with σ on every channel, as S-Comparison did before
    params = library.params
    one_sigma = copy.copy(library)
    stripped = {
        k: v for k, v in library.recognizers["s"].state_arrays().items() if not k.endswith("/tolerances")
    }
    model = SComparison.from_state(
        library.skills, stripped, params.creation_threshold, params.error_tolerance
    )
    one_sigma.recognizers = {**library.recognizers, "s": model}
    probe = _probe(logs)
    np.testing.assert_array_equal(loaded.score(probe)["s"], one_sigma.score(probe)["s"])


def test_an_ensemble_library_and_a_one_net_library_of_the_older_layout_load_and_score_as_trained(
    library, logs, tmp_path
):
    import copy

    from brec_inspect.models.context import ContextComparison
    from brec_inspect.models.context_net import EXTRA_MEMBERS as EXTRA

    demos = {"LEFT": [load_log(logs["left1"])], "RIGHT": [load_log(logs["right"])]}
    scaled = {k: [library.prepared(s) for s in v] for k, v in demos.items()}
    probe = _probe(logs)
    for members in (1, 3):
        with_context = copy.copy(library)
        model = ContextComparison(
            classifier="net", epochs=3, copies=1, members=members, rate_hz=library.params.rate_hz
        )
        with_context.recognizers = {**library.recognizers, "context": model.fit(scaled)}
        path = _save(with_context, tmp_path / f"members{members}.brec")
        with zipfile.ZipFile(path) as z:
            manifest = json.loads(z.read("manifest.json"))
            with np.load(io.BytesIO(z.read("arrays.npz")), allow_pickle=False) as npz:
                layers = sorted(k for k in npz.files if k.startswith(("context/w", "context/b", EXTRA)))
        if members == 1:  # exactly the arrays and the manifest entry of a file written before ensembles
            assert layers == ["context/b0", "context/b1", "context/w0", "context/w1"]
            assert "members" not in manifest["recognizers"]["context"]
        else:
            assert len(layers) == 8 and manifest["recognizers"]["context"]["members"] == 3
        loaded = SkillLibrary.load(path)
        assert loaded.recognizers["context"].members == members
        np.testing.assert_array_equal(loaded.score(probe)["context"], with_context.score(probe)["context"])
        assert loaded.to_bytes() == with_context.to_bytes()
    narrower = _with_arrays(with_context, lambda a: a.update({f"{EXTRA}b0": a[f"{EXTRA}b0"][:, :-1]}))
    _refused(_write_zip(tmp_path / "tampered.brec", narrower), "ensemble member's layer")
