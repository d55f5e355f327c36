"""Batch reports: the figure, the pages (escaping), the log list, and whole batches run inline, in local
processes and on a local Dask cluster (the pages must be the same bytes every way)."""

from __future__ import annotations

import html.parser
import io
import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLE_LOGS, run_cli

from brec_inspect.errors import BrecError, LogReadError
from brec_inspect.reports.batch import ReportOptions, run_batch, segments_csv
from brec_inspect.reports.batch_logs import expand_logs, longest_first, make_tasks, safe_stem
from brec_inspect.reports.figure import band_rows, render_activity_figure, render_report_figure
from brec_inspect.reports.page import IndexEntry, LinkedFile, render_index, render_log_page
from brec_inspect.reports.truth import TruthReading, read_truth, truth_path_for
from brec_inspect.results import Analysis, Interpretation, LibrarySummary, Segment
from brec_inspect.stream import EventStream, StreamSource

SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
HOSTILE = "<script>alert('x')</script> \"quoted\" & Tür $x_1$"
"""A user string that would run, break an attribute or be parsed as mathtext if anything forgot to escape."""


def make_analysis(
    log: str = "demo.csv", skills: tuple[str, ...] = SKILLS, label: str | None = None
) -> Analysis:
    """A 39 s demonstration at 10 Hz with smooth activity curves, four segments and one alternative."""
    n = 390
    t = np.arange(n) / 10.0
    phase = np.linspace(0, 6 * np.pi, n)
    x = 500 + 400 * np.sin(phase[:, None] + np.arange(8)[None, :])
    y = 15 * np.cos(phase[:, None] + np.arange(2)[None, :])
    stream = EventStream(t, x, y, tuple(f"ir{i}" for i in range(8)), ("left", "right"),
                         StreamSource(log, "csv", {}))  # fmt: skip
    activity = {
        m: np.clip(0.5 + 0.5 * np.sin(phase[:, None] * (k + 1) / 3 + np.arange(len(skills))[None, :]), 0, 1)
        for k, m in enumerate(("beta", "aann", "s", "combined"))
    }
    segments = (
        Segment(0.0, 14.0, skills[0], 0.8, label),
        Segment(14.0, 21.5, skills[1], 0.7),
        Segment(21.5, 32.0, skills[3 % len(skills)], 0.6),
        Segment(32.0, 38.9, skills[0], 0.75),
    )
    alternative = (Segment(0.0, 38.9, skills[-1], 0.4),)
    return Analysis(
        log=log, stream=stream, skills=skills, activity=activity, segmenting_method="combined",
        interpretations=(Interpretation(0.9, segments, "fine"), Interpretation(0.4, alternative, "coarse")),
        library=LibrarySummary("lib.brec", skills, (("FLW", "flw.csv", "ab" * 32),), "1"),
    )  # fmt: skip


def png_size(png: bytes) -> tuple[int, int]:
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])
    return width, height


class TextOf(html.parser.HTMLParser):
    """The text a browser shows, and every tag it would create (a <script> here means escaping failed)."""

    def __init__(self) -> None:
        super().__init__()
        self.text: list[str] = []
        self.tags: list[str] = []

    def handle_starttag(self, tag: str, attrs) -> None:
        self.tags.append(tag)

    def handle_data(self, data: str) -> None:
        self.text.append(data)

    @classmethod
    def of(cls, page: str) -> TextOf:
        parser = cls()
        parser.feed(page)
        return parser


# ------------------------------------------------------------------------------------------------- figure


def test_figure_is_a_stable_png_without_software_tag() -> None:
    analysis = make_analysis()
    png = render_report_figure(analysis)
    assert png == render_report_figure(analysis)
    assert b"matplotlib" not in png.lower() and b"Software" not in png
    width, height = png_size(png)
    assert width == 1200 and height > 800


def test_labels_and_truth_get_their_own_bands() -> None:
    analysis = make_analysis()
    labels = (Segment(0.0, 10.0, "FLW", 1.0, "along the wall"),)
    truth = (TruthReading("skills", analysis.segments), TruthReading("FLW/FRW", analysis.segments[:2]))
    assert [r.name for r in band_rows(analysis)] == ["suggested"]
    assert [r.name for r in band_rows(analysis, labels, truth)] == [
        "suggested", "labels", "truth: skills", "truth: FLW/FRW"
    ]  # fmt: skip
    plain, banded = render_report_figure(analysis), render_report_figure(analysis, labels, truth)
    assert png_size(banded)[1] > png_size(plain)[1]  # three more rows


def test_user_strings_are_drawn_literally() -> None:
    # "$x_1$" would be mathtext, "_x" would be dropped from a legend: both must simply be drawn.
    analysis = make_analysis(skills=("_x", "a$b", "FLW", HOSTILE, "Kurve"))
    png = render_report_figure(analysis, labels=(Segment(0, 10, "_x", 1.0, HOSTILE),))
    assert png_size(png)[0] == 1200
    assert png_size(render_activity_figure(analysis, "aann"))[0] > 0


def test_figure_colours_follow_the_skill_everywhere() -> None:
    from PIL import Image

    from brec_inspect.colors import skill_color

    png = render_report_figure(make_analysis())
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).reshape(-1, 3)
    for skill in ("FLW", "FRW", "CORRIDOR"):
        distance = np.abs(pixels.astype(int) - np.array(skill_color(skill))).sum(axis=1)
        assert (distance < 40).sum() > 500, skill  # curves, band and legend in the skill's colour


# --------------------------------------------------------------------------------------------------- page


def test_page_escapes_every_user_string() -> None:
    analysis = make_analysis(log=f"runs/{HOSTILE}.csv", skills=("FLW", HOSTILE, "AVOID", "CORRIDOR", "ÄÖÜ"),
                             label=HOSTILE)  # fmt: skip
    page = render_log_page(
        analysis, name=f"{HOSTILE}.csv", path=analysis.log, figure_png=render_report_figure(analysis),
        files=[LinkedFile(f"{HOSTILE}.segments.json", "segments")],
    )  # fmt: skip
    parsed = TextOf.of(page)
    assert "script" not in parsed.tags
    assert "<script>" not in page and "&lt;script&gt;" in page
    text = "".join(parsed.text)
    assert f"{HOSTILE}.csv" in text and "ÄÖÜ" in text
    assert text.count(HOSTILE) >= 4  # title, heading, skill, label, ...
    # The link points at the real file name (percent-encoded), and the page fetches nothing from outside.
    assert 'href="%3Cscript%3Ealert%28%27x%27%29%3C/script%3E' in page
    assert "http://" not in page and "https://" not in page
    assert "Content-Security-Policy" in page and "default-src 'none'" in page


def test_page_shows_segments_interpretations_and_summary() -> None:
    analysis = make_analysis(label="my wall")
    page = render_log_page(analysis, name="demo.csv", path="logs/demo.csv",
                           figure_png=render_report_figure(analysis))  # fmt: skip
    segments_table = page[page.index('id="segments"') : page.index("</table>", page.index('id="segments"'))]
    assert segments_table.count("<tr>") == 1 + 4
    assert ">14.0<" in segments_table and ">7.5<" in segments_table and "my wall" in segments_table
    assert "coarse" in page and "0.400" in page
    assert "flw.csv" in page and ("ab" * 6) in page and "lib.brec" in page
    assert "ir0, ir1" in page and "10.00 Hz" in page
    assert 'src="data:image/png;base64,iVBORw0KGgo' in page


def test_index_lists_failures_with_their_error() -> None:
    entries = [
        IndexEntry("good.csv", page="good.html", duration_s=39.0, skill_sequence=("FLW", "FRW")),
        IndexEntry(f"{HOSTILE}.csv", error=f"{HOSTILE}.csv: line 3: column 'ir2' is not a number"),
    ]
    page = render_index(entries, title="report", method="combined", library="default")
    parsed = TextOf.of(page)
    assert "script" not in parsed.tags
    text = "".join(parsed.text)
    assert "1 reported, 1 failed" in text
    assert f"{HOSTILE}.csv: line 3: column 'ir2' is not a number" in text
    assert 'href="good.html"' in page


# -------------------------------------------------------------------------------------------- files, logs


def test_truth_file_is_read_and_a_bad_one_is_named(tmp_path: Path) -> None:
    log = tmp_path / "run.csv"
    assert read_truth(log) == ()
    truth = {"log": "run.csv", "rate_hz": 10.0, "readings": [
        {"name": "skills", "segments": [{"start_s": 0.0, "end_s": 14.0, "skill": "FLW"}]}]}  # fmt: skip
    truth_path_for(log).write_text(json.dumps(truth))
    assert read_truth(log) == (TruthReading("skills", (Segment(0.0, 14.0, "FLW", 1.0),)),)
    truth_path_for(log).write_text('{"readings": [{"segments": [{"start_s": 0}]}]}')
    with pytest.raises(LogReadError, match=r"run\.truth\.json.*end_s"):
        read_truth(log)


def test_output_stems_are_unique_safe_and_never_the_index() -> None:
    tasks = make_tasks(
        ["a/run.csv", "b/run.csv", "c/RUN.bag", "index.csv", f"x/{HOSTILE}.csv", "bag_folder/"]
    )
    stems = [t.stem for t in tasks]
    assert stems[:4] == ["run", "run-2", "RUN-3", "index-log"]
    assert all(c.isascii() and (c.isalnum() or c in "._-") for c in stems[4])
    assert stems[5] == "bag_folder"
    assert safe_stem("...") == "log"


def test_logs_from_folders_globs_and_paths(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "bag").mkdir()  # a ROS2 bag: one log, not the files in it
    for name in (
        "b.csv",
        "a.csv",
        "sub/c.csv",
        "notes.json",
        ".hidden.csv",
        "bag/metadata.yaml",
        "bag/b_0.db3",
    ):
        (tmp_path / name).write_text("time,ir0\n0,1\n")
    found = expand_logs([str(tmp_path), str(tmp_path / "a.csv")])
    assert found == [str(tmp_path / n) for n in ("a.csv", "b.csv", "bag", "sub/c.csv")]
    assert expand_logs([str(tmp_path / "*.csv")]) == [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]
    assert expand_logs([str(tmp_path / "missing.csv")]) == [
        str(tmp_path / "missing.csv")
    ]  # fails in the batch
    with pytest.raises(BrecError, match="no file matches"):
        expand_logs([str(tmp_path / "*.bag")])
    # The report's own folder inside the logs' folder: its segment CSVs are not logs.
    found = expand_logs([str(tmp_path)], exclude=tmp_path / "sub")
    assert found == [str(tmp_path / n) for n in ("a.csv", "b.csv", "bag")]


def test_a_pool_gets_the_largest_logs_first(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    sizes = {
        "small.csv": 10,
        "large.csv": 3000,
        "same.csv": 10,
        "bag/metadata.yaml": 500,
        "bag/b_0.db3": 2000,
    }
    for name, size in sizes.items():
        (tmp_path / name).write_bytes(b"x" * size)
    logs = [str(tmp_path / n) for n in ("small.csv", "missing.csv", "bag", "same.csv", "large.csv")]
    ordered = [Path(t.log).name for t in longest_first(make_tasks(logs))]
    assert ordered == ["large.csv", "bag", "small.csv", "same.csv", "missing.csv"]  # ties as given


def test_segments_csv_has_one_row_per_segment() -> None:
    text = segments_csv(make_analysis(label='say "hi", then go').segments)
    lines = text.splitlines()
    assert lines[0] == "start_s,end_s,duration_s,skill,score,label"
    assert len(lines) == 5 and lines[1] == '0,14,14,FLW,0.8,"say ""hi"", then go"'


# -------------------------------------------------------------------------------------- batches (real)

DEMOS = ("l_demonstration.csv", "slalom_demonstration.csv")


def library_for_tests(folder: Path) -> str | None:
    """None (the shipped default library) when it is built, else a small library trained here on the sample
    skills, so the reports are tested on the real pipeline either way."""
    missing = [n for n in DEMOS if not (SAMPLE_LOGS / n).is_file()]
    if missing:
        pytest.skip(f"sample logs not generated yet: {missing}")
    from brec_inspect.models.library import SkillLibrary, TrainingParams, default_library_path

    if default_library_path().is_file():
        return None
    from brec_inspect.importers import load_log

    skills = sorted(p.stem for p in (SAMPLE_LOGS / "skills").glob("*.csv"))
    demos = {s: [load_log(SAMPLE_LOGS / "skills" / f"{s}.csv")] for s in skills}
    path = folder / "sample.brec"
    SkillLibrary.train(demos, TrainingParams(epochs=20)).save(path)
    return str(path)


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> str | None:
    return library_for_tests(tmp_path_factory.mktemp("library"))


def skills_args(library: str | None) -> list[str]:
    return ["--skills", library] if library else []


@pytest.fixture(scope="module")
def batch_logs(tmp_path_factory, library: str | None) -> Path:
    """The two demonstrations (with their truth) and a broken log."""
    folder = tmp_path_factory.mktemp("logs")
    for name in DEMOS:
        shutil.copy(SAMPLE_LOGS / name, folder / name)
        truth = SAMPLE_LOGS / name.replace(".csv", ".truth.json")
        if truth.is_file():
            shutil.copy(truth, folder / truth.name)
    (folder / "broken.csv").write_text(
        "time,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right\n0,1,2,oops,4,5,6,7,8,1,1\n"
    )
    return folder


@pytest.fixture(scope="module")
def inline_run(batch_logs: Path, library: str | None, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("inline")
    result = run_batch(
        expand_logs([str(batch_logs)]), ReportOptions(str(out), library=library), jobs=1, progress=False
    )
    assert [r.ok for r in result.results] == [False, True, True]  # broken.csv, l_..., slalom_...
    return out


def _pages(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.glob("*.html"))}


def _page_differences(out: Path, reference: Path) -> list[str]:
    """The pages of `out` that differ from `reference`'s, each with its first differing line: a short
    message (pytest's own diff of two multi-megabyte pages takes longer than the whole suite)."""
    mine, theirs = _pages(out), _pages(reference)
    found = [f"{name}: only in one run" for name in sorted(set(mine) ^ set(theirs))]
    for name in sorted(set(mine) & set(theirs)):
        if mine[name] != theirs[name]:
            a, b = mine[name].splitlines(), theirs[name].splitlines()
            line = next(
                (i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b))
            )
            x = a[line][:200] if line < len(a) else b""
            y = b[line][:200] if line < len(b) else b""
            found.append(f"{name}, line {line + 1}: {x!r} != {y!r}")
    return found


def test_batch_writes_pages_and_files(inline_run: Path) -> None:
    names = sorted(p.name for p in inline_run.iterdir())
    for stem in ("l_demonstration", "slalom_demonstration"):
        for suffix in (".html", ".png", ".segments.json", ".segments.csv"):
            assert f"{stem}{suffix}" in names
    assert "broken.html" not in names
    data = json.loads((inline_run / "l_demonstration.segments.json").read_text())
    assert data["segments"] and set(data["activity"]) == {"beta", "aann", "s", "context", "combined"}
    page = (inline_run / "l_demonstration.html").read_text()
    assert "truth: skills" not in page  # bands are in the figure; the page lists the readings as a table
    assert 'id="truth"' in page and "CORRIDOR" in page
    timings = json.loads((inline_run / "timings.json").read_text())
    assert {"import_s", "scoring_s", "plotting_s", "writing_s"} <= set(timings["logs"][1])
    (process,) = timings["processes"]  # inline: this one, every log one after the other
    assert process["logs"] == 3 and 0 <= process["first_log_at_s"] <= process["last_log_done_s"]
    assert process["busy_s"] <= timings["wall_s"] and timings["index_s"] >= 0


def test_a_process_is_never_busier_than_the_batch_ran() -> None:
    """One process whose log filled the whole batch: its busy time, rounded as timings.json rounds it,
    must not exceed the batch's wall time (rounded up, 0.29476 s read 0.2948 against an unrounded wall)."""
    from types import SimpleNamespace

    from brec_inspect.reports.batch_timings import batch_timings

    log = SimpleNamespace(log="a.csv", timings_s={}, span=(7, 100.0, 100.29476))
    timings = batch_timings("--jobs 1", (), 100.0, 0.29476, 0.0, [log])
    assert timings["processes"][0]["busy_s"] <= timings["wall_s"]


def test_a_broken_log_is_in_the_index_and_the_others_go_on(inline_run: Path) -> None:
    index = (inline_run / "index.html").read_text()
    text = "".join(TextOf.of(index).text)
    assert "2 reported, 1 failed" in text
    assert "broken.csv" in text and "ir2" in text and "failed" in text
    records = json.loads((inline_run / "index.json").read_text())
    assert [r["status"] for r in records] == ["failed", "ok", "ok"]
    assert records[0]["error"].count("\n") == 0


def test_two_processes_give_the_same_pages(
    batch_logs: Path, library: str | None, inline_run: Path, tmp_path: Path
) -> None:
    """Run as a user's process would be: the one that starts the workers draws nothing itself (no
    matplotlib, no torch: its imports would hold the workers' start back)."""
    import subprocess
    import sys

    code = (
        "import sys; from brec_inspect.reports.batch import ReportOptions, run_batch; "
        "from brec_inspect.reports.batch_logs import expand_logs; "
        f"options = ReportOptions({str(tmp_path)!r}, library={library!r}); "
        f"run_batch(expand_logs([{str(batch_logs)!r}]), options, jobs=2, progress=False); "
        "print(sorted(m for m in ('matplotlib', 'torch', 'numba') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"
    assert _page_differences(tmp_path, inline_run) == []
    processes = json.loads((tmp_path / "timings.json").read_text())["processes"]
    assert sum(p["logs"] for p in processes) == 3 and 1 <= len(processes) <= 2


@pytest.mark.slow
def test_a_dask_cluster_gives_the_same_pages(
    batch_logs: Path, library: str | None, inline_run: Path, tmp_path: Path
) -> None:
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None,
                      host="127.0.0.1") as cluster:  # fmt: skip
        result = run_batch(expand_logs([str(batch_logs)]), ReportOptions(str(tmp_path), library=library),
                           scheduler=cluster.scheduler_address, progress=False)  # fmt: skip
    assert len(result.failed) == 1
    assert _page_differences(tmp_path, inline_run) == []


def test_cli_report_shows_labels_and_sets_the_exit_code(
    batch_logs: Path, library: str | None, tmp_path: Path
) -> None:
    from brec_inspect.labels.spans import LabelSet, Span
    from brec_inspect.labels.store import open_labels, save_labels

    logs = tmp_path / "logs"
    logs.mkdir()
    log = logs / f"{HOSTILE.replace('/', '')}.csv"
    shutil.copy(batch_logs / "l_demonstration.csv", log)
    save_labels(open_labels(log), LabelSet((Span(0.0, 12.0, "FLW", 0.8, name=HOSTILE),)))
    shutil.copy(batch_logs / "broken.csv", logs / "broken.csv")
    out = tmp_path / "out"
    result = run_cli("report", str(logs / "*.csv"), "--out", str(out), "--jobs", "1", *skills_args(library))
    assert result.returncode == 1, result.stderr  # one log failed
    assert "reported 1 of 2 logs" in result.stdout
    assert "failed: " in result.stderr and "broken.csv" in result.stderr and "Traceback" not in result.stderr
    (page,) = (p for p in out.glob("*.html") if p.name != "index.html")
    text = page.read_text()
    segments = text[text.index('id="segments"') : text.index("</table>", text.index('id="segments"'))]
    assert "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &#34;quoted&#34;" in segments  # the user's label
    assert "<script>" not in text
    bad = run_cli("report", str(logs), "--out", str(out), "--method", "nope")
    assert bad.returncode == 2 and "--method" in bad.stderr


def test_rrd_recording_and_a_bad_labels_file(batch_logs: Path, library: str | None, tmp_path: Path) -> None:
    log = tmp_path / "run.csv"
    shutil.copy(batch_logs / "l_demonstration.csv", log)
    Path(f"{log}.labels.json").write_text("{not json")
    batch = run_batch(
        [str(log)], ReportOptions(str(tmp_path / "out"), library=library, rrd=True), jobs=1, progress=False
    )
    (result,) = batch.results
    assert result.ok, result.error
    assert (tmp_path / "out" / "run.rrd").read_bytes()[:4] == b"RRF2"
    page = (tmp_path / "out" / "run.html").read_text()
    assert 'href="run.rrd"' in page
    assert "labels not shown: " in page and "run.csv.labels.json" in page  # a note, not a failed log


def test_commands_other_than_report_do_not_import_matplotlib() -> None:
    import subprocess
    import sys

    code = (
        "import sys; from brec_inspect.cli.main import build_app; build_app(); "
        "print(sorted(m for m in ('matplotlib', 'rerun', 'dask', 'jinja2') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "matplotlib" not in out and "dask" not in out and "jinja2" not in out, out


def test_findings_measure_what_the_paper_describes() -> None:
    import dataclasses

    from lab.paper_figures import findings

    analysis = make_analysis()
    t = analysis.time_s
    levels = np.zeros((len(t), len(SKILLS)))
    levels[:, 0] = np.where(t < 20.0, 0.9, 0.0)  # FLW until 20 s
    levels[:, 1] = np.where(t >= 20.0, 0.8, 0.0)  # then FRW
    levels[:, 4] = 0.3  # SLALOM, never in the truth: a constant false alarm
    analysis = dataclasses.replace(analysis, activity={"aann": levels})
    truth = TruthReading("skills", (Segment(0.0, 20.0, "FLW", 1.0), Segment(20.0, 39.0, "FRW", 1.0)))
    found = findings("demo", "aann", analysis, truth)
    assert found.accuracy == pytest.approx(1.0)
    assert found.false_alarm == pytest.approx(0.3)
    assert found.boundary_error_s == pytest.approx(1.5)  # nearest suggested boundary: 21.5 s
    assert found.points == (3, 1)
    assert found.inactive == pytest.approx(0.0)


def test_paper_figures_are_regenerated(library: str | None, tmp_path: Path) -> None:
    from lab.paper_figures import FIGURES, main

    assert main(["--logs", str(SAMPLE_LOGS), "--out", str(tmp_path), *skills_args(library)]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("fig*.png"))
    assert len(pngs) == len(FIGURES) == 6
    assert pngs[0].startswith("fig4_l_beta") and pngs[-1].startswith("fig9_slalom_s")
    for png in tmp_path.glob("fig*.png"):
        assert png_size(png.read_bytes())[0] > 800
