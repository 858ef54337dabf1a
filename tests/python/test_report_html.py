"""``study paper`` writes ``report.html``: one self-contained page, opened here in headless
Chromium (Debian's ``chromium``; ``.ci/run`` installs it) through the DevTools protocol
(``websockets`` from PyPI): the page loads from the file with no console message of level
error, no uncaught exception and no network request, and every figure of the page is
laid out with a non-zero size.

The binary is ``$RAILCOSIM_BIN`` (default ``target/release/railcosim``).
"""

import asyncio
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest
from railcosim_bin import binary

websockets = pytest.importorskip("websockets")

REPO = Path(__file__).resolve().parents[2]


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    msg = (
        "\n\n*** SKIPPED: no chromium on the PATH, report.html was NOT tested in a browser. "
        "Install Debian's `chromium` package (.ci/run does: apt-get install -y chromium). ***\n"
    )
    print(msg)
    pytest.skip(msg)


def study(out: Path) -> None:
    cmd = [
        binary(), "study", "paper", "--in-process", "--quiet", "--track", "eq19",
        "--speeds", "120", "--duration", "8", "--settle", "3", "--out", str(out),
    ]
    subprocess.run(cmd, check=True, capture_output=True, timeout=600)


class DevTools:
    """A minimal DevTools-protocol client: commands by id, events collected."""

    def __init__(self, ws):
        self.ws = ws
        self.next_id = 0
        self.events = []

    async def call(self, method, **params):
        self.next_id += 1
        my_id = self.next_id
        await self.ws.send(json.dumps({"id": my_id, "method": method, "params": params}))
        while True:
            msg = json.loads(await asyncio.wait_for(self.ws.recv(), 60))
            if msg.get("id") == my_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    async def wait_event(self, method, timeout=60):
        for e in self.events:
            if e.get("method") == method:
                return e
        while True:
            msg = json.loads(await asyncio.wait_for(self.ws.recv(), timeout))
            self.events.append(msg)
            if msg.get("method") == method:
                return msg


MEASURE = """
JSON.stringify(Array.from(document.querySelectorAll('figure')).map(f => {
  const svg = f.querySelector('svg');
  const r = f.getBoundingClientRect();
  const s = svg ? svg.getBoundingClientRect() : {width: 0, height: 0};
  return {id: f.id, w: r.width, h: r.height, svg_w: s.width, svg_h: s.height,
          texts: svg ? svg.querySelectorAll('text').length : 0};
}))
"""


async def inspect(browser: str, page: Path, profile: Path):
    proc = subprocess.Popen(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--remote-debugging-port=0", f"--user-data-dir={profile}", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )
    try:
        url = None
        for line in proc.stderr:
            m = re.search(r"DevTools listening on (ws://\S+)", line)
            if m:
                url = m.group(1)
                break
        assert url, "chromium printed no DevTools address"
        async with websockets.connect(url, max_size=None) as ws:
            cdp = DevTools(ws)
            target = await cdp.call("Target.createTarget", url="about:blank")
            session = await cdp.call("Target.attachToTarget", targetId=target["targetId"], flatten=True)
            sid = session["sessionId"]

            async def call(method, **params):
                cdp.next_id += 1
                my_id = cdp.next_id
                await ws.send(json.dumps({"id": my_id, "sessionId": sid, "method": method, "params": params}))
                while True:
                    msg = json.loads(await asyncio.wait_for(ws.recv(), 60))
                    if msg.get("id") == my_id:
                        if "error" in msg:
                            raise RuntimeError(f"{method}: {msg['error']}")
                        return msg.get("result", {})
                    cdp.events.append(msg)

            for domain in ("Runtime.enable", "Log.enable", "Network.enable", "Page.enable"):
                await call(domain)
            await call("Page.navigate", url=page.as_uri())
            await cdp.wait_event("Page.loadEventFired")
            result = await call("Runtime.evaluate", expression=MEASURE, returnByValue=True)
            figures = json.loads(result["result"]["value"])
            title = await call("Runtime.evaluate", expression="document.title", returnByValue=True)
            return figures, title["result"]["value"], cdp.events
    finally:
        proc.kill()
        proc.wait()


def test_report_html_opens_in_chromium_with_every_figure_drawn():
    browser = chromium()
    out = Path(tempfile.mkdtemp(prefix="railcosim-report-")) / "study"
    study(out)
    page = out / "report.html"
    assert page.exists() and (out / "tables.md").exists()
    html = page.read_text()
    # Self-contained: nothing is fetched (the only URL is the SVG namespace).
    assert not re.search(r"\s(src|href)=", html), "report.html refers to another file"

    profile = Path(tempfile.mkdtemp(prefix="railcosim-chromium-"))
    figures, title, events = asyncio.run(inspect(browser, page, profile))

    assert title == "railcosim study paper"
    errors = [
        e for e in events
        if e.get("method") == "Runtime.exceptionThrown"
        or (e.get("method") == "Runtime.consoleAPICalled" and e["params"]["type"] == "error")
        or (e.get("method") == "Log.entryAdded" and e["params"]["entry"]["level"] == "error")
    ]
    assert not errors, f"console errors: {errors}"
    requests = [
        e["params"]["request"]["url"] for e in events if e.get("method") == "Network.requestWillBeSent"
    ]
    assert requests == [page.as_uri()], f"the page fetched more than itself: {requests}"

    ids = [f["id"] for f in figures]
    assert ids == ["study-eq19", "fig16-eq19-120kmh", "fig17-eq19-120kmh"], ids
    for f in figures:
        assert f["w"] > 0 and f["h"] > 0 and f["svg_w"] > 100 and f["svg_h"] > 100, f
        assert f["texts"] > 10, f"{f['id']}: no labels drawn"
