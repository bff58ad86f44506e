"""The docs site and a fresh report.html, opened in a real browser (headless Chromium).

Each page is loaded over HTTP from this machine (127.0.0.1) and checked as a reader would meet
it: every image loaded (``naturalWidth > 0``), nothing wider than the window
(``scrollWidth <= innerWidth``), no error in the console or thrown by a script, no request to
another host. The browser is driven through the Chrome DevTools Protocol on a websocket.

Chromium is Debian's ``chromium`` package (``tools/install-system-deps.sh`` installs it);
without it the run stops before its first test with one line (conftest.py): a check that skips
where it cannot run would pass on every machine that lacks the browser.
"""

import contextlib
import functools
import http.server
import itertools
import json
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from test_docs import ROOT, built_site
from websockets.sync.client import connect

pytestmark = pytest.mark.slow  # the docs site read in a browser: the long tier

CHROMIUM = "/usr/bin/chromium"
WIDTHS = (1280, 412)  # a desktop window and a phone's
DOCS_PAGES = ("", "getting-started/", "method/", "tutorials/online-learning/",
              "tutorials/nn-smc/", "tutorials/urdf-arm/", "tutorials/faults/", "results/",
              "adaptive-filter/", "api/network/", "source/emran/network/rbf.py/")

CHECK_PAGE = """(() => {
  const clipped = e => {
    for (let a = e.parentElement; a && a !== document.body; a = a.parentElement) {
      if (getComputedStyle(a).overflowX !== 'visible') return true;
    }
    return false;
  };
  const images = Array.from(document.images);
  const root = document.documentElement;
  return {
    images: images.length,
    broken: images.filter(i => !(i.complete && i.naturalWidth > 0))
                  .map(i => i.getAttribute('src').slice(0, 80)),
    scrollWidth: root.scrollWidth,
    innerWidth: window.innerWidth,
    // what sticks out, unclipped by a scrolling box: a box past the window's edge, or a box
    // whose content spills out of it (a long unbroken line in a <pre>)
    widest: Array.from(document.body.querySelectorAll('*'))
      .filter(e => (e.getBoundingClientRect().right > window.innerWidth + 1 ||
                    (e.scrollWidth > e.clientWidth + 1 &&
                     getComputedStyle(e).overflowX === 'visible')) && !clipped(e))
      .slice(-3).map(e => e.tagName.toLowerCase() + (e.className ? '.' + e.className : '')
                     + ' "' + (e.textContent || '').trim().slice(0, 40) + '"'),
  };
})()"""


class Browser:
    """Headless Chromium and one page (a flat CDP session), events collected per load."""

    def __init__(self, profile):
        self._stack = contextlib.ExitStack()
        if not Path(CHROMIUM).is_file():
            pytest.fail(f"{CHROMIUM} is missing: bash tools/install-system-deps.sh")
        self.process = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", "--remote-debugging-port=0",
             "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port_file = Path(profile) / "DevToolsActivePort"
        deadline = time.monotonic() + 30
        while not (port_file.is_file() and len(port_file.read_text().split()) == 2):
            if time.monotonic() > deadline or self.process.poll() is not None:
                self.close()
                pytest.fail("Chromium did not open its DevTools port within 30 s")
            time.sleep(0.1)
        port, path = port_file.read_text().split()
        self.ids = itertools.count(1)
        self.events = []
        try:
            self.ws = self._stack.enter_context(
                connect(f"ws://127.0.0.1:{port}{path}", max_size=None, open_timeout=30))
            target = self.call("Target.createTarget", url="about:blank")["targetId"]
            self.session = self.call("Target.attachToTarget", targetId=target,
                                     flatten=True)["sessionId"]
            for domain in ("Page", "Runtime", "Log", "Network"):
                self.call(f"{domain}.enable", session=True)
        except BaseException:
            self.close()
            raise

    def call(self, method, session=False, timeout=60, **params):
        """Send one CDP command and return its result; events that arrive meanwhile are kept."""
        message = {"id": next(self.ids), "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        self.ws.send(json.dumps(message))
        deadline = time.monotonic() + timeout
        while True:
            reply = json.loads(self.ws.recv(timeout=max(0.1, deadline - time.monotonic())))
            if reply.get("id") == message["id"]:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]
            self.events.append(reply)

    def wait_for(self, method, timeout=60):
        deadline = time.monotonic() + timeout
        while not any(e.get("method") == method for e in self.events):
            self.events.append(json.loads(self.ws.recv(timeout=max(0.1, deadline
                                                                     - time.monotonic()))))

    def drain(self, seconds):
        """Collect the events of the next ``seconds`` (late console errors, lazy loads)."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                self.events.append(json.loads(self.ws.recv(timeout=left)))
            except TimeoutError:
                break

    def open(self, url, width):
        """Load ``url`` in a ``width``-pixel window; (page facts, errors, requested URLs)."""
        # a window of that width (not a phone's zoomed-out layout viewport, which would widen
        # innerWidth to fit whatever overflows)
        self.call("Emulation.setDeviceMetricsOverride", session=True, width=width, height=900,
                  deviceScaleFactor=1, mobile=False)
        self.events = []
        self.call("Page.navigate", session=True, url=url)
        self.wait_for("Page.loadEventFired")
        self.drain(0.3)
        facts = self.call("Runtime.evaluate", session=True, expression=CHECK_PAGE,
                          returnByValue=True, awaitPromise=True)["result"]["value"]
        errors, requests = [], []
        for event in self.events:
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.exceptionThrown":
                errors.append(params["exceptionDetails"].get("text", "exception"))
            elif method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
                errors.append(" ".join(str(a.get("value", a.get("description", "")))
                                       for a in params["args"]))
            elif method == "Log.entryAdded" and params["entry"]["level"] == "error" and not \
                    params["entry"].get("url", "").endswith("/favicon.ico"):
                # (the browser asks for /favicon.ico by itself; a page without one is no error)
                errors.append(f"{params['entry']['text']} ({params['entry'].get('url', '')})")
            elif method == "Network.requestWillBeSent":
                requests.append(params["request"]["url"])
            elif method == "Network.loadingFailed" and not params.get("canceled"):
                errors.append(f"request failed: {params.get('errorText')}")
        return facts, errors, requests

    def close(self):
        self._stack.close()
        self.process.terminate()
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


class Served:
    """The local server's address and the folder it serves."""

    def __init__(self, url, root):
        self.url, self.root = url, root


@pytest.fixture(scope="module")
def server():
    """A local HTTP server over a folder holding the site and the report (127.0.0.1 only)."""
    root = Path(tempfile.mkdtemp(prefix="emran-browser-"))
    _reproduce()
    shutil.copytree(built_site()[0], root / "site")
    report = report_folder()
    shutil.copytree(report, root / "report")
    # the report rebuilt from the committed results file, as `emran report` writes it
    done = subprocess.run([sys.executable, "-m", "emran.cli", "report",
                           str(ROOT / "docs" / "results" / "results.json"), "--out",
                           str(root / "committed")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    _small_sweep(root / "sweep")
    process, faults = _faults()
    _, stderr = process.communicate()
    assert process.returncode == 0, stderr[-2000:]
    shutil.copytree(faults, root / "faults")
    handler = functools.partial(_QuietHandler, directory=str(root))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield Served(f"http://127.0.0.1:{httpd.server_address[1]}", root)
    httpd.shutdown()
    httpd.server_close()
    shutil.rmtree(root, ignore_errors=True)


@functools.cache
def _reproduce():
    """Start the fast path of the command a user runs (one seed, --quick) into a fresh folder;
    it runs while the site builds."""
    out = Path(tempfile.mkdtemp(prefix="emran-report-")) / "results"
    process = subprocess.Popen([sys.executable, "-m", "emran.cli", "reproduce", "--quick",
                                "--seeds", "1", "--out", str(out)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    return process, out


@functools.cache
def _faults():
    """Start ``emran faults --quick`` into a fresh folder (it runs while the site builds)."""
    out = Path(tempfile.mkdtemp(prefix="emran-faults-")) / "faults"
    process = subprocess.Popen([sys.executable, "-m", "emran.cli", "faults", "--quick", "--out",
                                str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    return process, out


def _small_sweep(folder):
    """A sweep's results folder and its report: two controllers, two scenarios, two draws of
    1-s runs, run serially here (the cluster has its own tests in test_sweep.py)."""
    from emran.sweep import load_spec
    from emran.sweep.engine import run_serial
    from emran.sweep.report import write_report
    from emran.sweep.store import ResultStore

    spec = load_spec({
        "draws": 2, "seed": 3, "duration": 1.0,
        "controllers": [{"name": "SMC"}, {"name": "TDE-SMC"}],
        "uncertainty": {"mass_error": {"uniform": [-0.1, 0.1]}},
        "scenarios": {"no_payload": {}, "payload": {"uncertainty": {
            "payload_mass": {"uniform": [1.0, 2.0]}, "payload_time": {"fixed": 0.5}}}}})
    specs = spec.expand()
    store = ResultStore(folder)
    store.create({"spec": spec.to_json(), "draws": spec.draws, "runs": len(specs)})
    store.write(run_serial(specs))
    write_report(folder)


@functools.cache
def report_folder():
    """The folder of a fresh report.html."""
    process, out = _reproduce()
    _, stderr = process.communicate()
    assert process.returncode == 0, stderr[-2000:]
    assert (out / "report.html").is_file()
    return out


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    chromium = Browser(tmp_path_factory.mktemp("chromium-profile"))
    yield chromium
    chromium.close()


def check(browser, url, width):
    facts, errors, requests = browser.open(url, width)
    host = urlsplit(url).netloc
    elsewhere = [r for r in requests
                 if not r.startswith(("data:", "blob:")) and urlsplit(r).netloc != host]
    problems = []
    if facts["broken"]:
        problems.append(f"images not loaded: {facts['broken']}")
    if facts["scrollWidth"] > facts["innerWidth"]:
        problems.append(f"page {facts['scrollWidth']} px wide in a {facts['innerWidth']} px "
                        f"window; overflowing: {facts['widest']}")
    if errors:
        problems.append(f"console errors: {errors}")
    if elsewhere:
        problems.append(f"requests to another host: {elsewhere}")
    return facts, problems


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("page", DOCS_PAGES)
def test_docs_page_reads_cleanly(browser, server, page, width):
    facts, problems = check(browser, f"{server.url}/site/{page}", width)
    assert not problems, "\n".join(problems)


def test_the_tutorials_figures_are_drawn(browser, server):
    for page in ("tutorials/online-learning/", "tutorials/nn-smc/", "results/"):
        facts, problems = check(browser, f"{server.url}/site/{page}", WIDTHS[0])
        assert facts["images"] >= 1, page


# Both widths: on a phone-wide window the report's wide tables scroll in their own boxes.
REPORT_WIDTHS = WIDTHS


@pytest.mark.parametrize("width", REPORT_WIDTHS)
def test_report_reads_cleanly(browser, server, width):
    facts, problems = check(browser, f"{server.url}/report/report.html", width)
    assert facts["images"] >= 13  # the counterparts of Figs. 2-14
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("width", REPORT_WIDTHS)
def test_report_of_the_committed_results_reads_cleanly(browser, server, width):
    facts, problems = check(browser, f"{server.url}/committed/report.html", width)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("width", REPORT_WIDTHS)
@pytest.mark.parametrize("page", ("sweep/report.html", "faults/faults.html"))
def test_sweep_and_faults_reports_read_cleanly(browser, server, page, width):
    facts, problems = check(browser, f"{server.url}/{page}", width)
    assert not problems, "\n".join(problems)
    if page.startswith("sweep"):
        assert facts["images"] >= 2  # the IAE distributions of both cells


def test_a_broken_page_is_caught(browser, server):
    """The checks themselves: a missing image, a too-wide block, a console error and a request
    to another host (here localhost by name, still this machine) each fail the page."""
    port = urlsplit(server.url).port
    (server.root / "checks").mkdir(exist_ok=True)
    (server.root / "checks" / "broken.html").write_text(
        "<!doctype html><html><body><img src='missing.png'>"
        f"<img src='http://localhost:{port}/site/assets/images/favicon.png'>"
        "<div style='width:3000px'>wide</div><script>console.error('boom')</script>"
        "</body></html>")
    facts, problems = check(browser, f"{server.url}/checks/broken.html", WIDTHS[0])
    text = "\n".join(problems)
    assert "images not loaded: ['missing.png']" in text
    assert "px wide in a 1280 px window" in text
    assert "boom" in text
    assert f"requests to another host: ['http://localhost:{port}/" in text
