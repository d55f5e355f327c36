"""Report pages in a real headless chromium: they load from file:// with no console error and no dialog,
show their title and segment table, the screenshot is not blank, and hostile names stay text.

The browser is driven over the DevTools protocol (websocket-client), so console messages, exceptions,
CSP violations and JavaScript dialogs are seen as events, not guessed from a screenshot. Screenshots are
kept under artifacts/ to look at.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from chromium import DevTools, headless_chromium, png_pixels
from conftest import SAMPLE_LOGS

pytestmark = pytest.mark.browser

HOSTILE = "<script>alert('x')</script> \"q\" Tür"
"""A label / file name that would open a dialog if any page forgot to escape it."""
HOSTILE_FILE = HOSTILE.replace("/", "")
"""The same as a file name (no '/')."""


@dataclass
class PageVisit:
    title: str
    heading: str
    segment_rows: int
    console_errors: list[str] = field(default_factory=list)
    dialogs: list[str] = field(default_factory=list)
    screenshot: bytes = b""


def visit_page(browser: DevTools, url: str, timeout_s: float = 30.0) -> PageVisit:
    """Load `url`, wait for it, and collect what it shows and every console error and dialog it raised."""
    browser.events.clear()
    browser.call("Page.navigate", url=url)
    deadline = time.monotonic() + timeout_s
    while browser.evaluate("document.readyState") != "complete":
        assert time.monotonic() < deadline, f"{url} did not finish loading"
        time.sleep(0.05)
    time.sleep(0.3)  # let late console messages arrive
    browser.evaluate("1")
    page = PageVisit(
        title=str(browser.evaluate("document.title")),
        heading=str(
            browser.evaluate("document.querySelector('h1') && document.querySelector('h1').textContent")
        ),
        segment_rows=int(
            browser.evaluate("document.querySelectorAll('#segments tbody tr, #logs tbody tr').length")
        ),
        screenshot=browser.screenshot(),
    )
    for event in browser.events:
        method, params = event["method"], event.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert", "warning"):
            page.console_errors.append(json.dumps(params.get("args")))
        elif method == "Runtime.exceptionThrown":
            page.console_errors.append(json.dumps(params.get("exceptionDetails")))
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") in ("error", "warning"):
            page.console_errors.append(params["entry"].get("text", ""))
        elif method == "Page.javascriptDialogOpening":
            page.dialogs.append(params.get("message", ""))
    return page


def not_blank(png: bytes) -> tuple[float, int]:
    pixels = png_pixels(png)
    return float(pixels.std()), len(np.unique(pixels.reshape(-1, 3), axis=0))


@pytest.fixture(scope="module")
def browser() -> Iterator[DevTools]:
    with headless_chromium(
        1300, 1400, domains=("Page", "Runtime", "Log"), profile_prefix="brec-report-chromium-"
    ) as b:
        yield b


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """`brec-inspect report` of the two demonstrations, one copy named and labeled with hostile strings."""
    from test_reports import library_for_tests

    from brec_inspect.labels.spans import LabelSet, Span
    from brec_inspect.labels.store import open_labels, save_labels
    from brec_inspect.reports.batch import ReportOptions, run_batch
    from brec_inspect.reports.batch_logs import expand_logs

    library = library_for_tests(tmp_path_factory.mktemp("library"))
    log = SAMPLE_LOGS / "l_demonstration.csv"
    logs = tmp_path_factory.mktemp("logs")
    for name in ("l_demonstration", "slalom_demonstration"):
        for suffix in (".csv", ".truth.json"):
            if (SAMPLE_LOGS / f"{name}{suffix}").is_file():
                shutil.copy(SAMPLE_LOGS / f"{name}{suffix}", logs / f"{name}{suffix}")
    hostile_log = logs / f"{HOSTILE_FILE}.csv"
    shutil.copy(log, hostile_log)
    labels = open_labels(hostile_log)
    save_labels(
        labels, LabelSet((Span(0.0, 10.0, "FLW", 0.8, name=HOSTILE), Span(10.0, 12.0, "FRW", 0.5, name="ok")))
    )
    (logs / "broken.csv").write_text("not a log at all\n")
    out = tmp_path_factory.mktemp("report")
    run_batch(expand_logs([str(logs)]), ReportOptions(str(out), library=library), jobs=1, progress=False)
    return out


def _check(visit: PageVisit, screenshot_path: Path) -> None:
    screenshot_path.parent.mkdir(exist_ok=True)
    screenshot_path.write_bytes(visit.screenshot)
    assert visit.console_errors == []
    assert visit.dialogs == []
    spread, colours = not_blank(visit.screenshot)
    assert spread > 5 and colours > 50, (spread, colours)  # a blank page is one flat colour


def test_index_page_in_chromium(browser: DevTools, report: Path, artifacts: Path) -> None:
    visit = visit_page(browser, (report / "index.html").as_uri())
    _check(visit, artifacts / "report_index.png")
    assert visit.title.startswith("brec-inspect report: 4 logs")
    assert visit.segment_rows == 4
    text = browser.evaluate("document.body.innerText")
    assert "broken.csv" in text and "failed" in text
    assert f"{HOSTILE_FILE}.csv" in text  # the file name, shown literally


def test_log_page_in_chromium(browser: DevTools, report: Path, artifacts: Path) -> None:
    visit = visit_page(browser, (report / "l_demonstration.html").as_uri())
    _check(visit, artifacts / "report_l_demonstration.png")
    assert visit.title == "l_demonstration.csv · brec-inspect report"
    assert visit.heading == "l_demonstration.csv"
    assert visit.segment_rows >= 2
    assert browser.evaluate("document.getElementById('figure').naturalWidth") == 1200


def test_hostile_names_and_labels_stay_text(browser: DevTools, report: Path, artifacts: Path) -> None:
    page = next(p for p in report.glob("*.html") if p.name.startswith("script_alert"))
    visit = visit_page(browser, page.as_uri())
    _check(visit, artifacts / "report_hostile.png")
    assert visit.heading == f"{HOSTILE_FILE}.csv"
    assert browser.evaluate("document.scripts.length") == 0
    cells = browser.evaluate("[...document.querySelectorAll('#segments td')].map(td => td.textContent)")
    assert HOSTILE in cells


def test_the_browser_check_can_fail(browser: DevTools, tmp_path: Path) -> None:
    """A page that does run a script (no escaping, no CSP) is caught: dialog and console error seen."""
    page = tmp_path / "unsafe.html"
    page.write_text(
        "<!DOCTYPE html><title>unsafe</title><h1>x</h1><script>console.error('boom'); alert('x')</script>"
    )
    visit = visit_page(browser, page.as_uri())
    assert visit.dialogs == ["x"]
    assert any("boom" in e for e in visit.console_errors)


def test_a_page_of_hostile_strings_stays_text(browser: DevTools, tmp_path: Path, artifacts: Path) -> None:
    """The page alone (built from a constructed analysis), so this runs before any library exists."""
    from test_reports import make_analysis

    from brec_inspect.reports.figure import render_report_figure
    from brec_inspect.reports.page import LinkedFile, render_log_page

    analysis = make_analysis(log=f"{HOSTILE}.csv", skills=("FLW", HOSTILE, "AVOID", "CORRIDOR", "SLALOM"),
                             label=HOSTILE)  # fmt: skip
    page = tmp_path / "hostile.html"
    html = render_log_page(
        analysis, name=f"{HOSTILE}.csv", path=analysis.log, figure_png=render_report_figure(analysis),
        files=[LinkedFile(f"{HOSTILE}.json", HOSTILE)],
    )  # fmt: skip
    page.write_text(html, encoding="utf-8")
    visit = visit_page(browser, page.as_uri())
    _check(visit, artifacts / "report_hostile_constructed.png")
    assert visit.heading == f"{HOSTILE}.csv" and visit.segment_rows == 4
    assert browser.evaluate("document.scripts.length") == 0
    assert browser.evaluate("document.querySelector('#files a').getAttribute('href')").startswith(
        "%3Cscript%3E"
    )
    cells = browser.evaluate("[...document.querySelectorAll('#segments td')].map(td => td.textContent)")
    assert HOSTILE in cells
