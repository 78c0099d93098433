#!/usr/bin/env python3
"""Load report pages in headless Chromium through the DevTools protocol and check them.

usage: browser_check.py CHROMIUM OUTDIR PAGE [--study SUMMARY_JSON] [--all-rows] ...

For every page: it loads from file:// with no console error, no uncaught exception, no dialog
and no request other than the page itself; a screenshot of the top of the page is not blank.
For a study page (--study, with the study's summary.json): the table holds one row per
evaluation (all of them with --all-rows, through #size=all; else the first page); a mouse click
on the first objective's header puts the best evaluation first, Enter on it reverses the order,
and the fragment #sort=objective sorts the same way on load.
"""
import asyncio
import base64
import io
import json
import os
import re
import subprocess
import sys
import time

import websockets
from PIL import Image, ImageStat


class Page:
    def __init__(self, ws, session):
        self.ws, self.session, self.next_id = ws, session, 100
        self.events, self.waiters = [], {}

    async def pump(self):
        try:
            await self.read()
        except websockets.ConnectionClosed:
            pass

    async def read(self):
        async for raw in self.ws:
            msg = json.loads(raw)
            if "id" in msg and msg["id"] in self.waiters:
                self.waiters.pop(msg["id"]).set_result(msg)
            elif "method" in msg:
                self.events.append(msg)

    async def call(self, method, **params):
        self.next_id += 1
        fut = asyncio.get_running_loop().create_future()
        self.waiters[self.next_id] = fut
        cmd = {"id": self.next_id, "method": method, "params": params}
        if self.session:
            cmd["sessionId"] = self.session
        await self.ws.send(json.dumps(cmd))
        msg = await asyncio.wait_for(fut, 30)
        if "error" in msg:
            raise RuntimeError(f"{method}: {msg['error']}")
        return msg.get("result", {})

    async def eval(self, expr):
        r = await self.call("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expr}: {r['exceptionDetails']}")
        return r["result"].get("value")

    async def goto(self, url):
        n = len(self.events)
        t0 = time.monotonic()
        await self.call("Page.navigate", url=url)
        while not any(e["method"] == "Page.loadEventFired" for e in self.events[n:]):
            if time.monotonic() - t0 > 30:
                raise RuntimeError(f"{url}: no load event in 30 s")
            await asyncio.sleep(0.05)
        return time.monotonic() - t0


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


async def check(chromium, outdir, pages):
    proc = subprocess.Popen(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--remote-debugging-port=0", f"--user-data-dir={outdir}/profile", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        url = None
        t0 = time.monotonic()
        while url is None and time.monotonic() - t0 < 30:
            line = proc.stderr.readline()
            m = re.search(r"DevTools listening on (ws://\S+)", line)
            url = m.group(1) if m else None
        if url is None:
            fail("chromium did not start")
        async with websockets.connect(url, max_size=2**27) as ws:
            browser = Page(ws, None)
            pump = asyncio.create_task(browser.pump())
            target = (await browser.call("Target.createTarget", url="about:blank"))["targetId"]
            session = (await browser.call("Target.attachToTarget", targetId=target, flatten=True))["sessionId"]
            page = Page(ws, session)
            page.waiters = browser.waiters  # one socket, one reader
            page.events = browser.events
            for domain in ["Page", "Runtime", "Log", "Network"]:
                await page.call(f"{domain}.enable")
            await page.call("Emulation.setDeviceMetricsOverride", width=1280, height=900,
                            deviceScaleFactor=1, mobile=False)
            for path, summary, all_rows in pages:
                await check_page(page, os.path.abspath(path), summary, all_rows, outdir)
            pump.cancel()
    finally:
        proc.terminate()
        proc.wait(10)


async def check_page(page, path, summary, all_rows, outdir):
    base = "file://" + path
    await page.goto("about:blank")
    page.events.clear()
    secs = await page.goto(base + ("#size=all" if all_rows else ""))
    await asyncio.sleep(0.3)
    problems = []
    for e in page.events:
        m, p = e["method"], e.get("params", {})
        if m == "Runtime.exceptionThrown":
            problems.append(f"exception: {p['exceptionDetails'].get('text')} {p['exceptionDetails'].get('exception', {}).get('description', '')}")
        elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert", "warning"):
            problems.append(f"console {p['type']}: {[a.get('value') for a in p.get('args', [])]}")
        elif m == "Log.entryAdded" and p["entry"]["level"] in ("error", "warning"):
            problems.append(f"log {p['entry']['level']}: {p['entry'].get('text')} {p['entry'].get('url', '')}")
        elif m == "Page.javascriptDialogOpening":
            problems.append(f"dialog: {p.get('message')}")
        elif m == "Network.requestWillBeSent":
            u = p["request"]["url"]
            if u.split("#")[0] != base:
                problems.append(f"network request: {u[:120]}")
    if problems:
        fail(f"{path}:\n  " + "\n  ".join(problems))
    shot = await page.call("Page.captureScreenshot", format="png")
    img = Image.open(io.BytesIO(base64.b64decode(shot["data"]))).convert("L")
    png = os.path.join(outdir, os.path.basename(os.path.dirname(path)) + ".png")
    img.save(png)
    sd = ImageStat.Stat(img).stddev[0]
    if sd < 10:
        fail(f"{path}: the screenshot of the top is blank (grey-level SD {sd:.1f}; {png})")
    print(f"ok: {path} loads in {secs:.2f} s, no console error, no network request, screenshot SD {sd:.0f}")
    if summary is None:
        return
    s = json.load(open(summary))
    n, best = s["evaluations"], s["best"]["id"]
    rows = await page.eval("document.querySelectorAll('#evals-table tbody tr').length")
    declared = await page.eval("+document.getElementById('evals').dataset.rows")
    want = n if all_rows else min(n, 100)
    if rows != want or declared != n:
        fail(f"{path}: {rows} rows shown ({declared} in the table), expected {want} of {n} evaluations")
    first_id = "+document.querySelector('#evals-table tbody tr td').textContent"
    # A click on the first objective's header, as a user would.
    box = await page.eval("""(() => { const th = document.querySelector('#evals-table th.g-objective button');
        th.scrollIntoView({block: 'center'}); const r = th.getBoundingClientRect();
        return [r.x + r.width / 2, r.y + r.height / 2]; })()""")
    t0 = time.monotonic()
    for kind in ["mousePressed", "mouseReleased"]:
        await page.call("Input.dispatchMouseEvent", type=kind, x=box[0], y=box[1], button="left", clickCount=1)
    got = await page.eval(first_id)
    if got != best:
        fail(f"{path}: after a click on the objective's header the first row is #{got}, not the best #{best}")
    print(f"ok: click on the objective header sorts, best #{best} first ({time.monotonic() - t0:.2f} s)")
    # Enter on the focused header reverses the order.
    await page.eval("document.querySelector('#evals-table th.g-objective button').focus()")
    for kind in ["keyDown", "keyUp"]:
        extra = {"text": "\r"} if kind == "keyDown" else {}
        await page.call("Input.dispatchKeyEvent", type=kind, key="Enter", code="Enter",
                        windowsVirtualKeyCode=13, **extra)
    order = await page.eval("document.querySelector('#evals-table th.g-objective').getAttribute('aria-sort')")
    if order != "descending" or await page.eval(first_id) == best:
        fail(f"{path}: Enter on the sorted header did not reverse the order ({order})")
    print("ok: Enter on the focused header reverses the order")
    await page.goto("about:blank")
    await page.goto(base + "#sort=objective")
    got = await page.eval(first_id)
    if got != best:
        fail(f"{path}: with #sort=objective the first row is #{got}, not the best #{best}")
    print(f"ok: #sort=objective puts the best #{best} first")


def main():
    chromium, outdir, *rest = sys.argv[1:]
    pages, i = [], 0
    while i < len(rest):
        path, summary, all_rows = rest[i], None, False
        i += 1
        while i < len(rest) and rest[i].startswith("--"):
            if rest[i] == "--study":
                summary, i = rest[i + 1], i + 2
            elif rest[i] == "--all-rows":
                all_rows, i = True, i + 1
            else:
                fail(f"unknown option {rest[i]}")
        pages.append((path, summary, all_rows))
    asyncio.run(check(chromium, outdir, pages))


if __name__ == "__main__":
    main()
