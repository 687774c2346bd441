"""A small numpy renderer for ``render_mode="rgb_array"``: no display, no drawing library.

A frame shows the course from above (x–y; the planar VTOL from the side, x–z): the legs between
waypoints, each waypoint's acceptance circle (radius r_tol; green once reached), the path flown
so far and the vehicle.
"""

from __future__ import annotations

import numpy as np

SIZE = 256
_BACKGROUND = (255, 255, 255)
_LEG = (200, 200, 200)
_TARGET = (60, 90, 200)
_REACHED = (40, 170, 60)
_PATH = (90, 90, 90)
_VEHICLE = (220, 40, 40)


def _disc(img: np.ndarray, cx: float, cy: float, r: float, color, ring: bool = False) -> None:
    h, w, _ = img.shape
    x0, x1 = max(int(cx - r - 1), 0), min(int(cx + r + 2), w)
    y0, y1 = max(int(cy - r - 1), 0), min(int(cy + r + 2), h)
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d = np.hypot(xx + 0.5 - cx, yy + 0.5 - cy)
    mask = np.abs(d - r) < 0.9 if ring else d <= r
    img[y0:y1, x0:x1][mask] = color


def _polyline(img: np.ndarray, xy: np.ndarray, color) -> None:
    if len(xy) == 0:
        return
    h, w, _ = img.shape
    seg = np.diff(xy, axis=0)
    pts = [xy[:1]]
    for p, d in zip(xy[:-1], seg):
        k = max(int(np.ceil(np.hypot(*d))), 1)
        pts.append(p + np.outer(np.arange(1, k + 1) / k, d))
    pix = np.concatenate(pts).astype(int)
    ok = (pix[:, 0] >= 0) & (pix[:, 0] < w) & (pix[:, 1] >= 0) & (pix[:, 1] < h)
    img[pix[ok, 1], pix[ok, 0]] = color


def frame(points: np.ndarray, reached, r_tol: float, trail: np.ndarray, kind: str, size: int = SIZE) -> np.ndarray:
    """The frame (``size`` × ``size`` × 3, uint8) of the waypoints ``points`` (N × 3, reached
    flags ``reached``), the positions flown ``trail`` (M × 3, the last one the vehicle's)."""
    axes = (0, 2) if kind == "vtol2d" else (0, 1)
    pts = np.asarray(points, dtype=float).reshape(-1, 3)[:, axes]
    path = np.asarray(trail, dtype=float).reshape(-1, 3)[:, axes]
    path = path[np.all(np.isfinite(path), axis=1)]
    both = np.concatenate([pts, path]) if len(path) else pts
    lo, hi = both.min(axis=0) - r_tol - 0.5, both.max(axis=0) + r_tol + 0.5
    scale = (size - 8) / max(float(np.max(hi - lo)), 1e-9)
    centre = (lo + hi) / 2

    def pix(p: np.ndarray) -> np.ndarray:
        q = (p - centre) * scale + size / 2
        return np.stack([q[:, 0], size - q[:, 1]], axis=1)  # y (or z) up

    img = np.empty((size, size, 3), dtype=np.uint8)
    img[:] = _BACKGROUND
    wp = pix(pts)
    _polyline(img, wp, _LEG)
    for i, (x, y) in enumerate(wp):
        done = i < len(reached) and bool(reached[i])
        _disc(img, x, y, r_tol * scale, _REACHED if done else _TARGET, ring=True)
        _disc(img, x, y, 2.0, _REACHED if done else _TARGET)
    if len(path):
        trail_px = pix(path)
        _polyline(img, trail_px, _PATH)
        _disc(img, trail_px[-1, 0], trail_px[-1, 1], 4.0, _VEHICLE)
    return img


def course_frame(course, trail, r_tol: float, kind: str) -> np.ndarray:
    """The frame of a native env's ``course()`` (points with the dummy point last, reached flags)
    and the positions flown ``trail`` (the single env's and the vector env's ``render``)."""
    points, reached = course
    return frame(points[:-1], reached, r_tol, np.array(trail), kind)
