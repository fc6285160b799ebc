#!/usr/bin/python3
"""Loads tec's viewer pages (tec/io/view.hpp) in headless chromium, driven over the DevTools
protocol on a pipe (--remote-debugging-pipe: the standard library is enough, no websocket).

  view_browser.py PAGE_WRITER PAGES_DIR [EXTRA_PAGE.html ...]
  view_browser.py --load PAGE.html ...      (only: each page loads and draws, no console error)
  (TEC_VIEW_SCREENSHOTS=DIR keeps the screenshots there)

PAGE_WRITER is the test executable whose Catch case "view: browser pages" writes
pattern.html and size_goal.html into $TEC_VIEW_PAGES_DIR. Every page (those two and the
extra ones, e.g. a tec-explore run's view.html) must load with no console error and no
uncaught exception, and draw. On pattern.html (a plane seen from above, the target on its
left half): a screenshot shows the target's colour on the left and the zero colour on the
right; selecting "coverage" and moving the slider through the page's own controls from the
first frame to the last turns the right half from blue to red.

Exit 0 = passed, 1 = failed, 77 = skipped (no chromium: ctest SKIP_RETURN_CODE).
"""
import base64
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

WIDTH, HEIGHT, PANEL = 1000, 700, 330  # viewport, and the page's side panel width (CSS)


def skip(why):
    print("SKIPPED: " + why)
    sys.exit(77)


def fail(why):
    print("FAILED: " + why)
    sys.exit(1)


def chromium():
    for c in ("/usr/bin/chromium", shutil.which("chromium") or "", shutil.which("chromium-browser") or ""):
        if c and os.access(c, os.X_OK):
            return c
    skip("chromium is not installed (Debian: apt-get install chromium); the viewer is not tested in a browser")


class Browser:
    """Chromium with the DevTools protocol on fds 3 (commands in) and 4 (replies out)."""

    def __init__(self, exe):
        self.profile = tempfile.mkdtemp(prefix="tec-view-chromium-")
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()

        def fds():  # in the child: the pipe ends at 3 and 4 (copies first: they may be 3 or 4 already)
            r, w = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(r, 3, inheritable=True)
            os.dup2(w, 4, inheritable=True)

        args = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--hide-scrollbars", "--user-data-dir=" + self.profile, "--remote-debugging-pipe",
                "--window-size=%d,%d" % (WIDTH, HEIGHT), "about:blank"]
        self.proc = subprocess.Popen(args, preexec_fn=fds, close_fds=False,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_child_r)
        os.close(from_child_w)
        self.buf = b""
        self.next_id = 0
        self.events = []
        self.session = None

    def close(self):
        try:
            self.send("Browser.close", session=False)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        shutil.rmtree(self.profile, ignore_errors=True)

    def _read_message(self, deadline):
        while b"\0" not in self.buf:
            if time.time() > deadline:
                fail("chromium did not answer within the time limit")
            chunk = os.read(self.from_child, 1 << 20)
            if not chunk:
                fail("chromium closed the DevTools pipe (exit code %s)" % self.proc.poll())
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def send(self, method, params=None, session=True, timeout=60):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session and self.session:
            msg["sessionId"] = self.session
        os.write(self.to_child, json.dumps(msg).encode() + b"\0")
        deadline = time.time() + timeout
        while True:
            m = self._read_message(deadline)
            if m.get("id") == self.next_id:
                if "error" in m:
                    fail("%s: %s" % (method, m["error"]))
                return m.get("result", {})
            self.events.append(m)

    def wait_event(self, method, timeout=60):
        deadline = time.time() + timeout
        for k, e in enumerate(self.events):
            if e.get("method") == method:
                return self.events.pop(k)
        while True:
            m = self._read_message(deadline)
            if m.get("method") == method:
                return m
            self.events.append(m)

    def open_page(self):
        targets = self.send("Target.getTargets", session=False)["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.send("Target.attachToTarget", {"targetId": page["targetId"], "flatten": True},
                                 session=False)["sessionId"]
        for m in ("Page.enable", "Runtime.enable", "Log.enable"):
            self.send(m)
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False})

    def evaluate(self, expression):
        r = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        if "exceptionDetails" in r:
            fail("evaluating %s: %s" % (expression, r["exceptionDetails"]))
        return r["result"].get("value")

    def errors(self):
        """Console errors and uncaught exceptions seen so far."""
        out = []
        for e in self.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.exceptionThrown":
                d = p["exceptionDetails"]
                out.append("exception: %s %s" % (d.get("text"), d.get("exception", {}).get("description", "")))
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append("console.%s: %s" % (p["type"], [a.get("value", a.get("description")) for a in p["args"]]))
            elif m == "Log.entryAdded" and p["entry"]["level"] == "error":
                out.append("log: %s (%s)" % (p["entry"]["text"], p["entry"].get("url", "")))
        return out

    def frames(self):
        return int(self.evaluate("Number(document.documentElement.dataset.tecFrames || 0)"))

    def wait_frames_above(self, n, what):
        deadline = time.time() + 60
        while self.frames() <= n:
            if self.errors():
                fail("%s: errors before the page drew: %s" % (what, self.errors()))
            if time.time() > deadline:
                fail("%s: the page did not draw (errors: %s)" % (what, self.errors()))
            time.sleep(0.05)

    def load(self, path):
        self.events.clear()
        self.send("Page.navigate", {"url": "file://" + os.path.abspath(path)})
        self.wait_event("Page.loadEventFired")
        self.wait_frames_above(0, path)
        errors = self.errors()
        if errors:
            fail("%s: console errors: %s" % (path, errors))
        if self.evaluate("document.documentElement.dataset.tecReady") != "1":
            fail("%s: the page's script did not finish" % path)

    def screenshot(self, name):
        png = base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])
        keep = os.environ.get("TEC_VIEW_SCREENSHOTS")  # a folder: keep the pictures to look at
        if keep:
            os.makedirs(keep, exist_ok=True)
            with open(os.path.join(keep, name + ".png"), "wb") as f:
                f.write(png)
        return png


def decode_png(data, rows_needed):
    """(width, height, bytes per pixel, the first `rows_needed` rows unfiltered) of an 8-bit
    RGB or RGBA PNG (only the rows the checks read: pure Python is slow)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("the screenshot is not a PNG")
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, color = struct.unpack(">IIBB", body[:10])
            if depth != 8 or color not in (2, 6):
                fail("unexpected PNG format: depth %d colour type %d" % (depth, color))
            bpp = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(min(h, rows_needed)):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, bpp, rows


HALF = 12  # half the side of a checked box, pixels


def region(png, fx, fy):
    """The non-white pixels of a (2 HALF)^2 box centred at fractions (fx, fy) of the canvas."""
    cx, cy = int(fx * (WIDTH - PANEL)), int(fy * HEIGHT)
    w, h, bpp, rows = decode_png(png, cy + HALF)
    px = [tuple(rows[y][x * bpp:x * bpp + 3]) for y in range(cy - HALF, cy + HALF) for x in range(cx - HALF, cx + HALF)]
    return [p for p in px if min(p) < 235], len(px)


def dominant(img, fx, fy):
    """'red', 'blue' or 'mixed': what the points in the box are coloured."""
    px, total = region(img, fx, fy)
    if len(px) < total // 2:
        return "empty (%d of %d pixels coloured)" % (len(px), total)
    r = sorted(p[0] for p in px)[len(px) // 2]
    g = sorted(p[1] for p in px)[len(px) // 2]
    b = sorted(p[2] for p in px)[len(px) // 2]
    if r > 140 and g < 90 and b < 90:
        return "red"
    if b > 130 and r < 90:
        return "blue"
    return "mixed (median %d,%d,%d)" % (r, g, b)


def expect(img, fx, fy, colour, what):
    got = dominant(img, fx, fy)
    if got != colour:
        fail("%s: the box at (%.2f, %.2f) of the canvas is %s, expected %s" % (what, fx, fy, got, colour))
    print("ok: %s: %s at (%.2f, %.2f)" % (what, colour, fx, fy))


def main():
    if len(sys.argv) < 3:
        fail("usage: view_browser.py PAGE_WRITER PAGES_DIR [EXTRA_PAGE.html ...]")
    exe = chromium()
    if sys.argv[1] == "--load":
        browser = Browser(exe)
        try:
            browser.open_page()
            for page in sys.argv[2:]:
                if not os.path.exists(page):
                    fail("%s does not exist" % page)
                browser.load(page)
                browser.screenshot(os.path.basename(os.path.dirname(os.path.abspath(page))) + "_" + os.path.basename(page)[:-5])
                print("ok: %s (%d bytes) loads and draws with no console error" % (page, os.path.getsize(page)))
        finally:
            browser.close()
        print("passed")
        return
    writer, pages = sys.argv[1], sys.argv[2]
    shutil.rmtree(pages, ignore_errors=True)
    env = dict(os.environ, TEC_VIEW_PAGES_DIR=pages)
    r = subprocess.run([writer, "view: browser pages"], env=env, capture_output=True, text=True)
    if r.returncode != 0:
        fail("the page writer failed:\n" + r.stdout + r.stderr)
    browser = Browser(exe)
    try:
        browser.open_page()
        pattern = os.path.join(pages, "pattern.html")
        browser.load(pattern)
        img = browser.screenshot("pattern_target")
        w, h = struct.unpack(">II", img[16:24])
        if (w, h) != (WIDTH, HEIGHT):
            fail("screenshot is %dx%d, expected %dx%d" % (w, h, WIDTH, HEIGHT))
        # the plane spans about 12..88 % of the canvas width: x = -0.08 m and +0.08 m
        expect(img, 0.30, 0.5, "red", "target field, x < 0 (p = 1)")
        expect(img, 0.70, 0.5, "blue", "target field, x > 0 (p = 0)")
        # through the page's own controls: the field selector, then the time slider
        n = browser.frames()
        browser.evaluate("""(() => { const s = document.getElementById('field');
            s.value = String([...s.options].findIndex(o => o.textContent.startsWith('coverage')));
            s.dispatchEvent(new Event('change')); const t = document.getElementById('tick');
            t.value = t.min; t.dispatchEvent(new Event('input')); })()""")
        browser.wait_frames_above(n, "coverage at tick 0")
        first = browser.screenshot("pattern_coverage_first")
        expect(first, 0.70, 0.5, "blue", "coverage at the first frame")
        n = browser.frames()
        browser.evaluate("""(() => { const t = document.getElementById('tick');
            t.value = t.max; t.dispatchEvent(new Event('input')); })()""")
        browser.wait_frames_above(n, "coverage at the last tick")
        last = browser.screenshot("pattern_coverage_last")
        expect(last, 0.70, 0.5, "red", "coverage at the last frame")
        if decode_png(first, HEIGHT)[3] == decode_png(last, HEIGHT)[3]:
            fail("moving the slider to the last frame did not change the picture")
        label = browser.evaluate("document.getElementById('tickLabel').textContent")
        if not label.startswith("tick 500 / 500"):
            fail("the tick label after the slider moved is '%s'" % label)
        print("ok: the slider moved to the last frame changes the picture (%s)" % label)
        # picking: a click at the canvas centre picks a point and shows its values
        cx, cy = (WIDTH - PANEL) // 2, HEIGHT // 2
        for kind in ("mousePressed", "mouseReleased"):
            browser.send("Input.dispatchMouseEvent", {"type": kind, "x": cx, "y": cy, "button": "left", "clickCount": 1})
        time.sleep(0.2)
        picked = browser.evaluate("document.getElementById('pick').textContent")
        if not picked.startswith("point ") or "coverage = " not in picked:
            fail("a click at the canvas centre picked nothing: '%s'" % picked)
        print("ok: a click picks %s" % picked.splitlines()[0])
        errors = browser.errors()
        if errors:
            fail("pattern.html: console errors while driving it: %s" % errors)
        for page in [os.path.join(pages, "size_goal.html")] + sys.argv[3:]:
            if not os.path.exists(page):
                fail("%s does not exist" % page)
            browser.load(page)
            browser.screenshot(os.path.basename(os.path.dirname(os.path.abspath(page))) + "_" + os.path.basename(page)[:-5])
            print("ok: %s (%d bytes) loads and draws with no console error" % (page, os.path.getsize(page)))
    finally:
        browser.close()
    print("passed")


if __name__ == "__main__":
    main()
