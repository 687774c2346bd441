#!/usr/bin/env python3
"""Browser test of the flight viewer (`flyonic view`, `flyonic fly --html`) in headless Chromium.

Generates pages with the flyonic binary, loads each in a real headless Chromium driven through the
DevTools protocol (a small client on the standard library: no pip packages), and checks that

- the page sets its ready flag after drawing the first frame and reports no script error;
- a screenshot is not blank: the canvas holds many pixels that differ from its background;
- scrubbing to the end (`#t=end`) puts every vehicle at the last position of its input file;
- the controls work: play advances time, the step key moves one sample, the slider scrubs, a drag
  orbits, the wheel zooms, `follow` centres the camera on the vehicle.

Usage (from the repository root, after `cargo build`):
  python3 tests/browser/viewer_test.py                       # the test; exit 1 on a failure
  python3 tests/browser/viewer_test.py --screenshot docs/img/viewer.png   # also write the README image
  python3 tests/browser/viewer_test.py --bench               # frame rate of large scenes (docs/performance.md)

Options: --flyonic PATH (default target/debug/flyonic, else target/release/flyonic), --chromium PATH.
"""

import argparse
import base64
import json
import math
import os
import re
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Relative to ROOT (the commands run there), so that the pages name no path of this machine.
POLICY_FLIGHT = os.path.join("results", "office_fast_min_time_stage6", "fly_final", "trajectory.json")
REFERENCE_LAP = os.path.join("tests", "data", "office_min_time_lap.csv")
BACKGROUND = (250, 250, 248)  # #fafaf8, the canvas background in viewer.js


# ----------------------------------------------------------------------------- DevTools client
class Browser:
    """One headless Chromium with one page, driven over the DevTools websocket."""

    def __init__(self, chromium, width, height):
        self.profile = tempfile.mkdtemp(prefix="flyonic-chromium-")
        self.proc = subprocess.Popen(
            [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-extensions", "--remote-debugging-port=0", f"--user-data-dir={self.profile}",
             f"--window-size={width},{height}", "--hide-scrollbars", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 30
        port = None
        while time.time() < deadline:
            line = self.proc.stderr.readline()
            m = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", line)
            if m:
                port = m.group(1)
                break
            if not line and self.proc.poll() is not None:
                break
        if port is None:
            self.close()
            raise RuntimeError("chromium did not start (no DevTools port)")
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
        page = next(t for t in targets if t["type"] == "page")
        self.sock = _ws_connect(page["webSocketDebuggerUrl"])
        self.next_id = 0
        self.call("Page.enable")
        self.call("Runtime.enable")

    def call(self, method, **params):
        self.next_id += 1
        _ws_send(self.sock, json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(_ws_recv(self.sock))
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    def eval(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def open(self, url, timeout=30):
        # Through about:blank, so that a URL that differs only after '#' loads a fresh document.
        self.call("Page.navigate", url="about:blank")
        self.call("Page.navigate", url=url)
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.eval("document.readyState === 'complete' && document.body && document.body.dataset.ready === '1'"):
                return
            if self.eval("document.getElementById('errors') ? document.getElementById('errors').textContent : ''"):
                return
            time.sleep(0.1)
        raise AssertionError(f"{url}: no ready flag after {timeout} s")

    def state(self):
        return json.loads(self.eval("document.getElementById('state').textContent"))

    def screenshot(self):
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])

    def mouse(self, kind, x, y, **extra):
        self.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, **extra)

    def key(self, key, code, key_code):
        for kind in ("keyDown", "keyUp"):
            self.call("Input.dispatchKeyEvent", type=kind, key=key, code=code, windowsVirtualKeyCode=key_code)

    def close(self):
        try:
            self.proc.terminate()
            self.proc.wait(timeout=10)
        except Exception:
            self.proc.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


def _ws_connect(url):
    m = re.match(r"ws://([^:/]+):(\d+)(/.*)", url)
    host, port, path = m.group(1), int(m.group(2)), m.group(3)
    sock = socket.create_connection((host, port), timeout=60)
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall((f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                  f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    reply = b""
    while b"\r\n\r\n" not in reply:
        reply += sock.recv(4096)
    if b" 101 " not in reply.split(b"\r\n")[0]:
        raise RuntimeError(f"websocket handshake failed: {reply[:200]!r}")
    return sock


def _ws_send(sock, text):
    data = text.encode()
    n = len(data)
    if n < 126:
        head = bytes([0x81, 0x80 | n])
    elif n < 65536:
        head = bytes([0x81, 0x80 | 126]) + struct.pack(">H", n)
    else:
        head = bytes([0x81, 0x80 | 127]) + struct.pack(">Q", n)
    mask = os.urandom(4)
    sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))


def _recv_exact(sock, n):
    out = bytearray()
    while len(out) < n:
        chunk = sock.recv(n - len(out))
        if not chunk:
            raise EOFError("DevTools connection closed")
        out += chunk
    return bytes(out)


def _ws_recv(sock):
    message = b""
    while True:
        b0, b1 = _recv_exact(sock, 2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack(">H", _recv_exact(sock, 2))[0]
        elif n == 127:
            n = struct.unpack(">Q", _recv_exact(sock, 8))[0]
        payload = _recv_exact(sock, n)
        if b0 & 0x0F in (0x1, 0x0):
            message += payload
            if b0 & 0x80:
                return message.decode()


# ----------------------------------------------------------------------------- PNG
def decode_png(data):
    """(width, height, rows of RGB tuples) of an 8-bit RGB or RGBA, non-interlaced PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, width = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and colour in (2, 6) and interlace == 0, "unsupported PNG"
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 0xFF
            elif f == 2:
                line[i] = (line[i] + b) & 0xFF
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 0xFF
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 0xFF
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        prev = line
    return width, height, rows


# ----------------------------------------------------------------------------- helpers
failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def run(cmd):
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stdout}{r.stderr}")
    return r.stdout


def last_position_json(path):
    with open(os.path.join(ROOT, path)) as f:
        return json.load(f)["points"][-1]["x_w"]


def last_position_csv(path):
    with open(os.path.join(ROOT, path)) as f:
        rows = [line.strip().split(",") for line in f if line.strip()]
    head = rows[0]
    return [float(rows[-1][head.index(c)]) for c in ("x", "y", "z")]


def close(a, b, tol=1e-3):
    return all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a, b))


def url(page, fragment=""):
    return "file://" + os.path.abspath(page) + (("#" + fragment) if fragment else "")


def canvas_pixels(browser, png):
    rect = browser.eval("(() => { const r = document.getElementById('view').getBoundingClientRect();"
                        " return [r.left, r.top, r.width, r.height]; })()")
    w, h, rows = decode_png(png)
    x0, y0 = int(rect[0]), int(rect[1])
    x1, y1 = min(w, int(rect[0] + rect[2])), min(h, int(rect[1] + rect[3]))
    return [rows[y][x] for y in range(y0, y1) for x in range(x0, x1)]


# ----------------------------------------------------------------------------- the test
def test_pages(browser, flyonic, tmp, screenshot_path):
    # 1. The office policy with the time-optimal reference lap overlaid (`flyonic view`).
    page = os.path.join(tmp, "office.html")
    run([flyonic, "view", POLICY_FLIGHT, "--label", "policy", "--reference", REFERENCE_LAP, "--out", page])
    browser.open(url(page, "t=end"))
    s = browser.state()
    check(s["ready"] and s["frames"] >= 1, "office page: ready flag after the first frame")
    check(not s["errors"] and not browser.eval("document.getElementById('errors').textContent"),
          f"office page: no script error {s['errors']}")
    want = [last_position_json(POLICY_FLIGHT), last_position_csv(REFERENCE_LAP)]
    for f, w in zip(s["flights"], want):
        check(close(f["x_w"], w), f"office page, #t=end: {f['label']} at its last position {f['x_w']} ≈ {w}")
    check(abs(s["t"] - s["t_end"]) < 1e-9, "office page, #t=end: the clock is at the end")
    png = browser.screenshot()
    pixels = canvas_pixels(browser, png)
    differ = sum(1 for p in pixels if max(abs(p[i] - BACKGROUND[i]) for i in range(3)) > 8)
    colours = len(set(pixels))
    check(differ > 0.01 * len(pixels) and colours > 50,
          f"office page: screenshot not blank ({differ} of {len(pixels)} canvas pixels drawn, {colours} colours)")

    # 2. Controls on the same page, from t = 0.
    browser.open(url(page))
    s0 = browser.state()
    check(s0["t"] == s0["t_start"] and not s0["playing"], "controls: the page opens paused at the start")
    browser.key("ArrowRight", "ArrowRight", 39)
    time.sleep(0.2)
    s1 = browser.state()
    check(abs(s1["t"] - 0.025) < 1e-9 and s1["flights"][0]["k"] == 1, f"controls: → steps one sample (t = {s1['t']})")
    browser.key("ArrowLeft", "ArrowLeft", 37)
    time.sleep(0.2)
    check(browser.state()["t"] == 0, "controls: ← steps back")
    browser.eval("document.getElementById('play').click()")
    time.sleep(1.0)
    s2 = browser.state()
    check(s2["t"] > 0.2 and s2["playing"], f"controls: play advances time (t = {s2['t']:.3f} s after 1 s)")
    browser.key(" ", "Space", 32)
    time.sleep(0.2)
    s3 = browser.state()
    time.sleep(0.3)
    check(not s3["playing"] and browser.state()["t"] == s3["t"], "controls: space pauses")
    browser.eval("(() => { const s = document.getElementById('time'); s.value = '1.5';"
                 " s.dispatchEvent(new Event('input')); })()")
    time.sleep(0.2)
    s4 = browser.state()
    check(abs(s4["t"] - 1.5) < 1e-9 and s4["flights"][0]["k"] == 60, f"controls: the slider scrubs (t = {s4['t']})")
    cam = s4["camera"]
    cx, cy = browser.eval("(() => { const r = document.getElementById('view').getBoundingClientRect();"
                          " return [r.left + r.width / 2, r.top + r.height / 2]; })()")
    browser.mouse("mousePressed", cx, cy, button="left", clickCount=1)
    browser.mouse("mouseMoved", cx + 80, cy + 30, button="left", buttons=1)
    browser.mouse("mouseReleased", cx + 80, cy + 30, button="left", clickCount=1)
    time.sleep(0.2)
    s5 = browser.state()
    check(s5["camera"]["yaw"] != cam["yaw"] and s5["camera"]["pitch"] != cam["pitch"], "controls: a drag orbits")
    browser.mouse("mouseWheel", cx, cy, deltaX=0, deltaY=200)
    time.sleep(0.2)
    s6 = browser.state()
    check(s6["camera"]["dist"] > s5["camera"]["dist"], "controls: the wheel zooms")
    browser.eval("document.getElementById('follow').click()")
    time.sleep(0.2)
    s7 = browser.state()
    check(s7["follow"] and close(s7["camera"]["target"], s7["flights"][0]["x_w"], 1e-9),
          "controls: follow centres the camera on the selected vehicle")
    check(not s7["errors"], f"controls: no script error {s7['errors']}")

    # 3. `flyonic fly --html` for the 2D tailsitter (circles in the x–z plane, the tailsitter).
    out = os.path.join(tmp, "vtol")
    printed = run([flyonic, "fly", "--env", "vtol2d", "--controller", "hover", "--out", out, "--html"])
    page2 = os.path.join(out, "trajectory.html")
    check(f"wrote {page2}" in printed, "fly --html: writes trajectory.html beside the flight")
    browser.open(url(page2, "t=end&axes=1"))
    s = browser.state()
    check(s["ready"] and not s["errors"], f"vtol2d page: ready, no script error {s['errors']}")
    w = last_position_json(os.path.join(out, "trajectory.json"))
    check(close(s["flights"][0]["x_w"], w), f"vtol2d page, #t=end: vehicle at the last position {w}")
    pixels = canvas_pixels(browser, browser.screenshot())
    differ = sum(1 for p in pixels if max(abs(p[i] - BACKGROUND[i]) for i in range(3)) > 8)
    check(differ > 0.005 * len(pixels), f"vtol2d page: screenshot not blank ({differ} pixels drawn)")

    if screenshot_path:
        browser.open(url(page, "t=1.9"))
        time.sleep(0.3)
        with open(screenshot_path, "wb") as f:
            f.write(browser.screenshot())
        print(f"wrote {screenshot_path}")


# ----------------------------------------------------------------------------- the benchmark
def lap_positions(waypoints, n, offset):
    """n positions along the closed polyline through the waypoints, shifted by offset in y."""
    legs = [(waypoints[i], waypoints[(i + 1) % len(waypoints)]) for i in range(len(waypoints))]
    lengths = [math.dist(a, b) for a, b in legs]
    total = sum(lengths)
    out = []
    for k in range(n):
        d = total * k / (n - 1)
        for (a, b), length in zip(legs, lengths):
            if d <= length or (a, b) == legs[-1]:
                u = min(1.0, d / length)
                out.append([a[0] + (b[0] - a[0]) * u, a[1] + (b[1] - a[1]) * u + offset,
                            a[2] + (b[2] - a[2]) * u + 0.3 * math.sin(k / 20)])
                break
            d -= length
    return out


def bench(browser, flyonic, tmp, seconds):
    hover_dir = os.path.join(tmp, "hover")
    run([flyonic, "fly", "--env", "office", "--controller", "hover", "--out", hover_dir])
    hover = os.path.join(hover_dir, "trajectory.json")
    with open(hover) as f:
        data = json.load(f)
    steps = len(data["points"]) - 1
    # Ten flights of the same length that move: the hover flight's records with positions along
    # laps of the office course (the cost of drawing grows with the path drawn, not its physics).
    moving = []
    for i in range(10):
        d = json.loads(json.dumps(data))
        for p, x in zip(d["points"], lap_positions(d["waypoints"][:-1], len(d["points"]), 0.15 * i)):
            p["x_w"] = x
        path = os.path.join(tmp, f"lap{i}.json")
        with open(path, "w") as f:
            json.dump(d, f)
        moving.append(path)
    cases = [
        (f"office hover, {steps} steps (1 flight)", [hover]),
        (f"office, one moving flight of {steps} steps", moving[:1]),
        (f"ten overlaid moving flights of {steps} steps", moving),
    ]
    runs = [(name, files, f"colour={colour}") for name, files in cases for colour in ("speed", "flight")]
    # Following the vehicle moves the camera every frame, so every layer is redrawn every frame.
    runs.append((cases[-1][0], moving, "colour=speed&follow=1"))
    results = []
    for name, files, mode in runs:
        page = os.path.join(tmp, f"bench{len(results)}.html")
        run([flyonic, "view", *files, "--out", page])
        browser.open(url(page, f"bench={seconds}&{mode}"))
        deadline = time.time() + seconds + 30
        while time.time() < deadline:
            s = browser.state()
            if s.get("bench", {}).get("done"):
                break
            time.sleep(0.25)
        b = s["bench"]
        check(b["done"] and not s["errors"], f"bench {name}, {mode}: finished without error")
        results.append((name, mode, b))
        print(f"{name:45s} {mode:22s}: {b['fps']:.1f} frames/s over {b['frames']} frames "
              f"(interval median {b['interval_ms_median']:.1f} ms, p95 {b['interval_ms_p95']:.1f} ms, "
              f"max {b['interval_ms_max']:.1f} ms; draw median {b['draw_ms_median']:.2f} ms)")
    return results


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--flyonic")
    ap.add_argument("--chromium", default=shutil.which("chromium") or shutil.which("chromium-browser")
                    or shutil.which("google-chrome"))
    ap.add_argument("--screenshot", help="write a screenshot of the office page here (README image)")
    ap.add_argument("--bench", action="store_true", help="measure the frame rate instead of testing")
    ap.add_argument("--seconds", type=float, default=5.0, help="length of each benchmark run")
    args = ap.parse_args()
    flyonic = args.flyonic or next((p for p in (os.path.join(ROOT, "target", d, "flyonic") for d in ("debug", "release"))
                                    if os.path.exists(p)), None)
    if not flyonic:
        sys.exit("no flyonic binary: run `cargo build` first or pass --flyonic PATH")
    if not args.chromium:
        sys.exit("no chromium: install it (Debian: apt-get install chromium) or pass --chromium PATH")
    tmp = tempfile.mkdtemp(prefix="flyonic-viewer-")
    browser = Browser(args.chromium, 1400, 860)
    try:
        if args.bench:
            bench(browser, flyonic, tmp, args.seconds)
        else:
            test_pages(browser, flyonic, tmp, args.screenshot)
    finally:
        browser.close()
        shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print(f"{len(failures)} check(s) failed")
        sys.exit(1)
    print("all viewer browser checks passed")


if __name__ == "__main__":
    main()
