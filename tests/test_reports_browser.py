"""Report pages in a real headless chromium: they load from file:// with no console error and no dialog,
show their title and segment table, the screenshot is not blank, and hostile names stay text.

The browser is driven over the DevTools protocol (websocket-client), so console messages, exceptions,
CSP violations and JavaScript dialogs are seen as events, not guessed from a screenshot. Screenshots are
kept under artifacts/ to look at.
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLE_LOGS

pytestmark = pytest.mark.browser

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars", "--mute-audio",
)  # fmt: skip
HOSTILE = "<script>alert('x')</script> \"q\" Tür"
"""A label / file name that would open a dialog if any page forgot to escape it."""
HOSTILE_FILE = HOSTILE.replace("/", "")
"""The same as a file name (no '/')."""


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    pytest.skip("chromium is not installed (apt-get install -y chromium)")


@dataclass
class PageVisit:
    title: str
    heading: str
    segment_rows: int
    console_errors: list[str] = field(default_factory=list)
    dialogs: list[str] = field(default_factory=list)
    screenshot: bytes = b""


class Browser:
    """One page of a headless chromium over its DevTools websocket; events are kept as they arrive."""

    def __init__(self, ws_url: str) -> None:
        import websocket

        self.ws = websocket.create_connection(ws_url, timeout=30, suppress_origin=True)
        self.next_id = 0
        self.events: list[dict] = []
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable")
        self.call(
            "Emulation.setDeviceMetricsOverride", width=1300, height=1400, deviceScaleFactor=1, mobile=False
        )

    def call(self, method: str, **params: object) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self.ws.recv())
            if message.get("id") == self.next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            if "method" in message:
                self.events.append(message)
                if message["method"] == "Page.javascriptDialogOpening":  # never leave a dialog blocking
                    self.ws.send(json.dumps({"id": 0, "method": "Page.handleJavaScriptDialog",
                                             "params": {"accept": True}}))  # fmt: skip

    def evaluate(self, expression: str) -> object:
        return self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"].get("value")

    def visit(self, url: str, timeout_s: float = 30.0) -> PageVisit:
        self.events.clear()
        self.call("Page.navigate", url=url)
        deadline = time.monotonic() + timeout_s
        while self.evaluate("document.readyState") != "complete":
            assert time.monotonic() < deadline, f"{url} did not finish loading"
            time.sleep(0.05)
        time.sleep(0.3)  # let late console messages arrive
        self.evaluate("1")
        visit = PageVisit(
            title=str(self.evaluate("document.title")),
            heading=str(
                self.evaluate("document.querySelector('h1') && document.querySelector('h1').textContent")
            ),
            segment_rows=int(
                self.evaluate("document.querySelectorAll('#segments tbody tr, #logs tbody tr').length")
            ),
            screenshot=base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"]),
        )
        for event in self.events:
            method, params = event["method"], event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert", "warning"):
                visit.console_errors.append(json.dumps(params.get("args")))
            elif method == "Runtime.exceptionThrown":
                visit.console_errors.append(json.dumps(params.get("exceptionDetails")))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") in ("error", "warning"):
                visit.console_errors.append(params["entry"].get("text", ""))
            elif method == "Page.javascriptDialogOpening":
                visit.dialogs.append(params.get("message", ""))
        return visit

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.ws.close()


@contextlib.contextmanager
def headless_chromium() -> Iterator[Browser]:
    binary = chromium()
    profile = tempfile.mkdtemp(prefix="brec-report-chromium-")
    port_file = Path(profile) / "DevToolsActivePort"
    proc = subprocess.Popen(
        [binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    browser = None
    try:
        deadline = time.monotonic() + 30
        while not (port_file.is_file() and port_file.read_text().strip()):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("chromium did not start its DevTools server")
            time.sleep(0.1)
        port = int(port_file.read_text().splitlines()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as response:
            pages = [t for t in json.load(response) if t.get("type") == "page"]
        browser = Browser(pages[0]["webSocketDebuggerUrl"])
        yield browser
    finally:
        if browser is not None:
            browser.close()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        shutil.rmtree(profile, ignore_errors=True)


def not_blank(png: bytes) -> tuple[float, int]:
    from PIL import Image

    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    return float(pixels.std()), len(np.unique(pixels.reshape(-1, 3), axis=0))


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with headless_chromium() as b:
        yield b


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """`brec-inspect report` of the two demonstrations, one copy named and labeled with hostile strings."""
    from test_reports import library_for_tests

    from brec_inspect.labels.spans import LabelSet, Span
    from brec_inspect.labels.store import open_labels, save_labels
    from brec_inspect.reports.batch import ReportOptions, expand_logs, run_batch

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


def test_index_page_in_chromium(browser: Browser, report: Path, artifacts: Path) -> None:
    visit = browser.visit((report / "index.html").as_uri())
    _check(visit, artifacts / "report_index.png")
    assert visit.title.startswith("brec-inspect report: 4 logs")
    assert visit.segment_rows == 4
    text = browser.evaluate("document.body.innerText")
    assert "broken.csv" in text and "failed" in text
    assert f"{HOSTILE_FILE}.csv" in text  # the file name, shown literally


def test_log_page_in_chromium(browser: Browser, report: Path, artifacts: Path) -> None:
    visit = browser.visit((report / "l_demonstration.html").as_uri())
    _check(visit, artifacts / "report_l_demonstration.png")
    assert visit.title == "l_demonstration.csv · brec-inspect report"
    assert visit.heading == "l_demonstration.csv"
    assert visit.segment_rows >= 2
    assert browser.evaluate("document.getElementById('figure').naturalWidth") == 1200


def test_hostile_names_and_labels_stay_text(browser: Browser, report: Path, artifacts: Path) -> None:
    page = next(p for p in report.glob("*.html") if p.name.startswith("script_alert"))
    visit = browser.visit(page.as_uri())
    _check(visit, artifacts / "report_hostile.png")
    assert visit.heading == f"{HOSTILE_FILE}.csv"
    assert browser.evaluate("document.scripts.length") == 0
    cells = browser.evaluate("[...document.querySelectorAll('#segments td')].map(td => td.textContent)")
    assert HOSTILE in cells


def test_the_browser_check_can_fail(browser: Browser, tmp_path: Path) -> None:
    """A page that does run a script (no escaping, no CSP) is caught: dialog and console error seen."""
    page = tmp_path / "unsafe.html"
    page.write_text(
        "<!DOCTYPE html><title>unsafe</title><h1>x</h1><script>console.error('boom'); alert('x')</script>"
    )
    visit = browser.visit(page.as_uri())
    assert visit.dialogs == ["x"]
    assert any("boom" in e for e in visit.console_errors)


def test_a_page_of_hostile_strings_stays_text(browser: Browser, tmp_path: Path, artifacts: Path) -> None:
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
    visit = browser.visit(page.as_uri())
    _check(visit, artifacts / "report_hostile_constructed.png")
    assert visit.heading == f"{HOSTILE}.csv" and visit.segment_rows == 4
    assert browser.evaluate("document.scripts.length") == 0
    assert browser.evaluate("document.querySelector('#files a').getAttribute('href')").startswith(
        "%3Cscript%3E"
    )
    cells = browser.evaluate("[...document.querySelectorAll('#segments td')].map(td => td.textContent)")
    assert HOSTILE in cells
