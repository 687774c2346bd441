// The flyonic flight viewer: draws the scene embedded in the page (courses, flights) on a Canvas 2D
// with a small perspective camera of its own. It shows data; it computes no physics. The page
// reports its state into <pre id="state"> (JSON) and script errors into <pre id="errors">, so that a
// headless browser can read both back; docs/viewer.md lists the URL parameters (#t=end, #bench=5, …).
"use strict";

const errors = [];
let writeState = () => {};
function reportError(message) {
  errors.push(String(message));
  const box = document.getElementById("errors");
  box.hidden = false;
  box.textContent = errors.join("\n");
  writeState();
}
window.onerror = (message, source, line, column) => {
  reportError(`${message} (line ${line}:${column})`);
};
window.addEventListener("unhandledrejection", (e) => reportError(`unhandled rejection: ${e.reason}`));

try {
  main();
} catch (e) {
  reportError(`${e && e.stack ? e.stack : e}`);
}

function main() {
  const scene = JSON.parse(document.getElementById("scene").textContent);
  const canvas = document.getElementById("view");
  let ctx = canvas.getContext("2d");
  const $ = (id) => document.getElementById(id);

  // ---------------------------------------------------------------- data
  const FLIGHT_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
    "#17becf", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"];
  const REFERENCE_COLOUR = "#222222";
  const SPEED_STOPS = [[13, 8, 135], [126, 3, 168], [204, 71, 120], [248, 149, 64], [222, 184, 0]];
  const N_BINS = 32;
  const SPEED_COLOURS = [];
  for (let b = 0; b < N_BINS; b++) SPEED_COLOURS.push(rampColour(b / (N_BINS - 1)));

  const courses = scene.courses;
  const planar = courses.length > 0 && courses.every((c) => c.planar);
  let vmax = 0;
  for (const f of scene.flights) for (const s of f.speed) if (s > vmax) vmax = s;
  vmax = niceCeil(vmax);

  let colourIndex = 0;
  const flights = scene.flights.map((f) => {
    const n = f.t.length;
    const pos = new Float64Array(3 * n);
    f.x_w.forEach((p, k) => pos.set(p, 3 * k));
    const bins = [];
    for (let b = 0; b < N_BINS; b++) bins.push([]);
    for (let k = 0; k + 1 < n; k++) bins[speedBin(0.5 * (f.speed[k] + f.speed[k + 1]))].push(k);
    return Object.assign({}, f, {
      n, pos,
      colour: f.reference ? REFERENCE_COLOUR : FLIGHT_COLOURS[colourIndex++ % FLIGHT_COLOURS.length],
      bins: bins.map((b) => Int32Array.from(b)),
      sx: new Float32Array(n), sy: new Float32Array(n), ok: new Uint8Array(n),
      k: 0, here: [0, 0, 0],
    });
  });
  const T0 = Math.min(...flights.map((f) => f.t[0]));
  const T1 = Math.max(...flights.map((f) => f.t[f.n - 1]));

  function speedBin(v) {
    const b = Math.floor((v / vmax) * N_BINS);
    return b < 0 ? 0 : b >= N_BINS ? N_BINS - 1 : b;
  }
  function rampColour(u) {
    const x = u * (SPEED_STOPS.length - 1);
    const i = Math.min(Math.floor(x), SPEED_STOPS.length - 2);
    const a = SPEED_STOPS[i], b = SPEED_STOPS[i + 1], w = x - i;
    const c = a.map((v, j) => Math.round(v + (b[j] - v) * w));
    return `rgb(${c[0]},${c[1]},${c[2]})`;
  }
  function niceCeil(v) {
    if (!(v > 0)) return 1;
    const e = Math.pow(10, Math.floor(Math.log10(v)));
    for (const m of [1, 2, 2.5, 5, 10]) if (m * e >= v) return m * e;
    return 10 * e;
  }

  // The latest sample at or before t (0 before the first), and the position between samples.
  function sampleIndex(f, t) {
    const ts = f.t;
    if (t <= ts[0]) return 0;
    if (t >= ts[f.n - 1]) return f.n - 1;
    let lo = 0, hi = f.n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  }
  function locate(f, t) {
    const k = sampleIndex(f, t);
    f.k = k;
    const w = k + 1 < f.n && t > f.t[k] ? (t - f.t[k]) / (f.t[k + 1] - f.t[k]) : 0;
    for (let i = 0; i < 3; i++) {
      const a = f.pos[3 * k + i];
      f.here[i] = w > 0 ? a + (f.pos[3 * k + 3 + i] - a) * w : a;
    }
  }

  // ---------------------------------------------------------------- view state
  const view = {
    t: T0, playing: false, rate: 1, follow: false, axes: false, future: true,
    colour: flights.filter((f) => !f.reference).length > 1 ? "flight" : "speed", scale: 8, selected: 0,
    target: [0, 0, 0], yaw: 0, pitch: 0, dist: 10, fov: (45 * Math.PI) / 180,
  };
  const bench = { seconds: 0, start: null, last: null, intervals: [], drawMs: [], done: false };
  let frames = 0, dirty = true, width = 1, height = 1, lastTs = null, lastPanel = -Infinity;

  function fitView() {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    const grow = (p, r) => {
      for (let i = 0; i < 3; i++) {
        lo[i] = Math.min(lo[i], p[i] - r);
        hi[i] = Math.max(hi[i], p[i] + r);
      }
    };
    for (const c of courses) for (const w of c.waypoints) grow(w, c.r_tol);
    for (const f of flights) for (let k = 0; k < f.n; k++) grow(f.x_w[k], 0);
    view.target = lo.map((v, i) => 0.5 * (v + hi[i]));
    view.yaw = planar ? -Math.PI / 2 : -Math.PI / 2 - 0.45;
    view.pitch = planar ? 0 : 0.62;
    // Move the camera until the box fills ~85 % of the canvas (a few rounds: perspective).
    view.dist = Math.max(1, 2 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
    for (let round = 0; round < 4; round++) {
      updateCamera();
      let fill = 0;
      for (let c = 0; c < 8; c++) {
        const p = project([c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]]);
        if (!p) { fill = 2; break; }
        fill = Math.max(fill, Math.abs(p[0] - width / 2) / (width / 2), Math.abs(p[1] - height / 2) / (height / 2));
      }
      view.dist *= Math.max(0.3, Math.min(3, fill / 0.85));
    }
    dirty = true;
  }

  // ---------------------------------------------------------------- camera
  const NEAR = 0.05;
  const cam = { eye: [0, 0, 0], r: [1, 0, 0], u: [0, 0, 1], f: [0, 1, 0], focal: 1 };
  function updateCamera() {
    const cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
    const back = [cp * Math.cos(view.yaw), cp * Math.sin(view.yaw), sp];
    cam.eye = view.target.map((v, i) => v + view.dist * back[i]);
    cam.f = back.map((v) => -v);
    const r = [cam.f[1], -cam.f[0], 0]; // f × z_up
    const rn = Math.hypot(r[0], r[1]) || 1;
    cam.r = [r[0] / rn, r[1] / rn, 0];
    const f = cam.f, q = cam.r;
    cam.u = [q[1] * f[2] - q[2] * f[1], q[2] * f[0] - q[0] * f[2], q[0] * f[1] - q[1] * f[0]];
    cam.focal = height / 2 / Math.tan(view.fov / 2);
  }
  // Camera coordinates (right, up, depth) of a world point, written into out.
  function toCam(x, y, z, out) {
    const dx = x - cam.eye[0], dy = y - cam.eye[1], dz = z - cam.eye[2];
    out[0] = dx * cam.r[0] + dy * cam.r[1] + dz * cam.r[2];
    out[1] = dx * cam.u[0] + dy * cam.u[1] + dz * cam.u[2];
    out[2] = dx * cam.f[0] + dy * cam.f[1] + dz * cam.f[2];
    return out;
  }
  const ca = [0, 0, 0], cb = [0, 0, 0], sc = [0, 0];
  function screen(c, out) {
    out[0] = width / 2 + (cam.focal * c[0]) / c[2];
    out[1] = height / 2 - (cam.focal * c[1]) / c[2];
    return out;
  }
  // Project a world point; null if behind the near plane. Returns [sx, sy, depth] (shared array).
  const proj = [0, 0, 0];
  function project(p) {
    toCam(p[0], p[1], p[2], ca);
    if (ca[2] < NEAR) return null;
    screen(ca, sc);
    proj[0] = sc[0]; proj[1] = sc[1]; proj[2] = ca[2];
    return proj;
  }
  // Add the visible part of the world segment a–b to the current path.
  function segment(a, b) {
    toCam(a[0], a[1], a[2], ca);
    toCam(b[0], b[1], b[2], cb);
    if (ca[2] < NEAR && cb[2] < NEAR) return;
    if (ca[2] < NEAR) clipNear(ca, cb);
    else if (cb[2] < NEAR) clipNear(cb, ca);
    screen(ca, sc);
    ctx.moveTo(sc[0], sc[1]);
    screen(cb, sc);
    ctx.lineTo(sc[0], sc[1]);
  }
  function clipNear(behind, front) {
    const w = (NEAR - behind[2]) / (front[2] - behind[2]);
    for (let i = 0; i < 3; i++) behind[i] += (front[i] - behind[i]) * w;
  }
  // A circle of radius rad around c in the plane spanned by the unit vectors e1, e2 (world).
  function circlePath(c, e1, e2, rad, steps) {
    let started = false;
    for (let s = 0; s <= steps; s++) {
      const a = (2 * Math.PI * s) / steps, ux = Math.cos(a) * rad, uy = Math.sin(a) * rad;
      const p = project([c[0] + e1[0] * ux + e2[0] * uy, c[1] + e1[1] * ux + e2[1] * uy,
        c[2] + e1[2] * ux + e2[2] * uy]);
      if (!p) { started = false; continue; }
      if (started) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]);
      started = true;
    }
  }

  // ---------------------------------------------------------------- drawing
  // Three layers: `base` (grid, course, whole paths faded) and `trail` (the paths up to now) are
  // redrawn only when the camera or what they show changes, and the trail grows by the segments
  // flown since the last frame; the canvas itself gets both layers and the vehicles every frame.
  const layers = { base: document.createElement("canvas"), trail: document.createElement("canvas"),
    camKey: "", baseKey: "", trailKey: "", trailK: null };
  const screenCtx = ctx;
  function onLayer(layer, clear, paint) {
    const c = layer.getContext("2d");
    c.setTransform(screenCtx.getTransform());
    if (clear) c.clearRect(0, 0, width, height);
    ctx = c;
    try { paint(); } finally { ctx = screenCtx; }
  }

  function draw() {
    const t0 = performance.now();
    for (const f of flights) locate(f, view.t);
    if (view.follow) {
      view.target = flights[view.selected].here.slice();
      // The camera moves every frame: the layers would be redrawn anyway, so draw straight onto
      // the canvas, each path once (faded ahead of the vehicle, solid behind).
      layers.camKey = "";
      updateCamera();
      for (const f of flights) projectPath(f);
      paintBase(false);
      for (const f of flights) {
        if (view.future) drawPath(f, f.k, f.n - 1, 0.28);
        drawPath(f, 0, f.k, 1);
      }
    } else {
      drawLayers();
    }
    const order = flights.map((f) => ({ f, d: toCam(f.here[0], f.here[1], f.here[2], [0, 0, 0])[2] }));
    order.sort((a, b) => b.d - a.d);
    for (const { f } of order) drawVehicle(f);
    drawScaleNote();
    frames++;
    dirty = false;
    if (bench.start !== null && !bench.done) bench.drawMs.push(performance.now() - t0);
  }

  function paintBase(withPaths) {
    ctx.fillStyle = "#fafaf8";
    ctx.fillRect(0, 0, width, height);
    drawGrid();
    for (const c of courses) drawCourse(c);
    if (withPaths && view.future) for (const f of flights) drawPath(f, 0, f.n - 1, 0.28);
  }

  function drawLayers() {
    const camKey = [...view.target, view.yaw, view.pitch, view.dist, width, height].join();
    if (camKey !== layers.camKey) {
      layers.camKey = camKey;
      updateCamera();
      for (const f of flights) projectPath(f);
      layers.baseKey = layers.trailKey = "";
    }
    const sel = flights[view.selected];
    const reached = sel.reached ? sel.reached[sel.k] : 0;
    const baseKey = [view.selected, reached, view.colour, view.future].join();
    if (baseKey !== layers.baseKey) {
      layers.baseKey = baseKey;
      onLayer(layers.base, true, () => paintBase(true));
    }
    const back = layers.trailK === null || flights.some((f, i) => f.k < layers.trailK[i]);
    const fresh = view.colour !== layers.trailKey || back;
    layers.trailKey = view.colour;
    onLayer(layers.trail, fresh, () => {
      flights.forEach((f, i) => drawPath(f, fresh ? 0 : layers.trailK[i], f.k, 1));
    });
    layers.trailK = flights.map((f) => f.k);
    ctx.drawImage(layers.base, 0, 0, width, height);
    ctx.drawImage(layers.trail, 0, 0, width, height);
  }

  function drawGrid() {
    const lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    const ax = planar ? [0, 2] : [0, 1];
    const grow = (p) => {
      for (let i = 0; i < 2; i++) {
        lo[i] = Math.min(lo[i], p[ax[i]]);
        hi[i] = Math.max(hi[i], p[ax[i]]);
      }
    };
    for (const c of courses) for (const w of c.waypoints) grow(w);
    for (const f of flights) { grow(f.x_w[0]); grow(f.x_w[f.n - 1]); }
    for (let i = 0; i < 2; i++) {
      lo[i] = Math.floor(lo[i]) - 2;
      hi[i] = Math.ceil(hi[i]) + 2;
    }
    const point = (u, v) => (planar ? [u, 0, v] : [u, v, 0]);
    for (const major of [false, true]) {
      ctx.beginPath();
      for (let u = lo[0]; u <= hi[0]; u++) if ((u % 5 === 0) === major) segment(point(u, lo[1]), point(u, hi[1]));
      for (let v = lo[1]; v <= hi[1]; v++) if ((v % 5 === 0) === major) segment(point(lo[0], v), point(hi[0], v));
      ctx.strokeStyle = major ? "#cfd4d7" : "#e8ebed";
      ctx.lineWidth = 1;
      ctx.stroke();
    }
    // World axes at the origin, 1 m long.
    const o = [0, 0, 0];
    [[[1, 0, 0], "#d33", "x"], [[0, 1, 0], "#2a2", "y"], [[0, 0, 1], "#33c", "z"]].forEach(([e, col, name]) => {
      if (planar && name === "y") return;
      ctx.beginPath();
      segment(o, e);
      ctx.strokeStyle = col;
      ctx.lineWidth = 2;
      ctx.stroke();
      const p = project(e);
      if (p) label(name, p[0] + 3, p[1] - 3, col);
    });
  }

  function label(text, x, y, colour) {
    ctx.font = "12px system-ui, sans-serif";
    ctx.lineWidth = 3;
    ctx.strokeStyle = "rgba(250,250,248,0.9)";
    ctx.strokeText(text, x, y);
    ctx.fillStyle = colour;
    ctx.fillText(text, x, y);
  }

  function drawCourse(c) {
    const w = c.waypoints, nT = c.n_targets, sel = flights[view.selected];
    const reached = sel.course === courses.indexOf(c) && sel.reached ? sel.reached[sel.k] : 0;
    // Segments between the targets, then the dotted leg to the dummy point.
    ctx.beginPath();
    for (let i = 0; i + 1 < nT; i++) segment(w[i], w[i + 1]);
    ctx.setLineDash([6, 4]);
    ctx.strokeStyle = "#8d979c";
    ctx.lineWidth = 1.5;
    ctx.stroke();
    ctx.beginPath();
    segment(w[nT - 1], w[nT]);
    ctx.setLineDash([2, 4]);
    ctx.strokeStyle = "#b5bcc0";
    ctx.stroke();
    ctx.setLineDash([]);
    // Waypoint spheres (3D: the silhouette circle; planar: the circle in the x–z plane), far first.
    const order = [];
    for (let i = 0; i < nT; i++) {
      const p = project(w[i]);
      if (p) order.push({ i, x: p[0], y: p[1], d: p[2] });
    }
    order.sort((a, b) => b.d - a.d);
    for (const { i, x, y, d } of order) {
      ctx.beginPath();
      if (c.planar) circlePath(w[i], [1, 0, 0], [0, 0, 1], c.r_tol, 48);
      else ctx.arc(x, y, (cam.focal * c.r_tol) / d, 0, 2 * Math.PI);
      const done = i < reached, next = i === reached;
      ctx.fillStyle = done ? "rgba(46,160,90,0.22)" : "rgba(70,130,170,0.10)";
      ctx.fill();
      ctx.strokeStyle = next ? "#e07b00" : done ? "rgba(46,140,80,0.8)" : "rgba(70,110,140,0.55)";
      ctx.lineWidth = next ? 2 : 1;
      ctx.stroke();
      ctx.fillStyle = i === 0 ? "#2a9d4b" : "#35556b";
      ctx.fillRect(x - 2.5, y - 2.5, 5, 5);
      // Targets are numbered as the env, `fly` and `plan` count them: 1 is the start.
      label(i === 0 ? "1 start" : String(i + 1), x + 6, y - 6, i === 0 ? "#2a9d4b" : "#35556b");
    }
    const p = project(w[nT]);
    if (p) {
      ctx.beginPath();
      ctx.moveTo(p[0] - 5, p[1] - 5); ctx.lineTo(p[0] + 5, p[1] + 5);
      ctx.moveTo(p[0] + 5, p[1] - 5); ctx.lineTo(p[0] - 5, p[1] + 5);
      ctx.strokeStyle = "#8d979c";
      ctx.lineWidth = 1.5;
      ctx.stroke();
      label("dummy", p[0] + 7, p[1] + 4, "#8d979c");
    }
  }

  function projectPath(f) {
    const pos = f.pos, sx = f.sx, sy = f.sy, ok = f.ok;
    const e = cam.eye, r = cam.r, u = cam.u, fw = cam.f, focal = cam.focal, cx = width / 2, cy = height / 2;
    for (let k = 0; k < f.n; k++) {
      const dx = pos[3 * k] - e[0], dy = pos[3 * k + 1] - e[1], dz = pos[3 * k + 2] - e[2];
      const depth = dx * fw[0] + dy * fw[1] + dz * fw[2];
      if (depth < NEAR) { ok[k] = 0; continue; }
      ok[k] = 1;
      sx[k] = cx + (focal * (dx * r[0] + dy * r[1] + dz * r[2])) / depth;
      sy[k] = cy - (focal * (dx * u[0] + dy * u[1] + dz * u[2])) / depth;
    }
  }

  // Samples from..to of a flight's path (projected by projectPath): by speed, one stroke per speed
  // bin, else one stroke in the flight's colour; references dashed.
  function drawPath(f, from, to, alpha) {
    if (to <= from) return;
    const sx = f.sx, sy = f.sy, ok = f.ok;
    ctx.setLineDash(f.reference ? [7, 5] : []);
    ctx.lineWidth = f.reference ? 2 : 2.5;
    ctx.lineJoin = "round";
    ctx.globalAlpha = alpha;
    if (view.colour === "speed" && !f.reference) {
      for (let b = 0; b < N_BINS; b++) {
        const segs = f.bins[b];
        let i = lowerBound(segs, from);
        if (i >= segs.length || segs[i] >= to) continue;
        ctx.beginPath();
        for (; i < segs.length && segs[i] < to; i++) {
          const k = segs[i];
          if (!ok[k] || !ok[k + 1]) continue;
          ctx.moveTo(sx[k], sy[k]);
          ctx.lineTo(sx[k + 1], sy[k + 1]);
        }
        ctx.strokeStyle = SPEED_COLOURS[b];
        ctx.stroke();
      }
    } else {
      ctx.beginPath();
      let pen = false;
      for (let k = from; k <= to; k++) {
        if (!ok[k]) { pen = false; continue; }
        if (pen) ctx.lineTo(sx[k], sy[k]); else ctx.moveTo(sx[k], sy[k]);
        pen = true;
      }
      ctx.strokeStyle = f.colour;
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
    ctx.setLineDash([]);
  }
  function lowerBound(a, v) {
    let lo = 0, hi = a.length;
    while (lo < hi) {
      const m = (lo + hi) >> 1;
      if (a[m] < v) lo = m + 1; else hi = m;
    }
    return lo;
  }

  // Body vector → world: v_W = R_W · v_B with R_W given row by row.
  function bodyToWorld(R, v) {
    return [R[0] * v[0] + R[1] * v[1] + R[2] * v[2],
      R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
      R[6] * v[0] + R[7] * v[1] + R[8] * v[2]];
  }
  function at(p, R, v, s) {
    const w = bodyToWorld(R, v);
    return [p[0] + s * w[0], p[1] + s * w[1], p[2] + s * w[2]];
  }

  function drawVehicle(f) {
    const p = f.here, k = f.k, s = view.scale;
    if (!planar) {
      // Shadow on the floor and a plumb line, for depth.
      const g = project([p[0], p[1], 0]);
      const q = project(p);
      if (g && q) {
        ctx.beginPath();
        ctx.moveTo(q[0], q[1]);
        ctx.lineTo(g[0], g[1]);
        ctx.strokeStyle = "rgba(0,0,0,0.15)";
        ctx.lineWidth = 1;
        ctx.stroke();
        ctx.beginPath();
        ctx.ellipse(g[0], g[1], 5, 2.5, 0, 0, 2 * Math.PI);
        ctx.fillStyle = "rgba(0,0,0,0.18)";
        ctx.fill();
      }
    }
    const R = f.r_w ? f.r_w[k] : null;
    const v = f.vehicle;
    if (!R || !v) {
      dot(p, 6, f.colour, true);
      if (R && (view.axes || !v)) drawAxes(p, R, s);
      return;
    }
    const axis = v.thrust_axis_b;
    const e1 = axis[2] ? [1, 0, 0] : [0, 1, 0], e2 = axis[2] ? [0, 1, 0] : [0, 0, 1];
    const w1 = bodyToWorld(R, e1), w2 = bodyToWorld(R, e2);
    const thrust = f.rotors ? f.rotors.thrust[k] : null;
    const tmax = f.rotors ? f.rotors.thrust_max : 1;
    if (v.kind === "tailsitter") {
      // A swept flying wing in the x_B–y_B plane, nose along +x_B.
      const wing = [[0.06, 0], [-0.02, 0.36], [-0.14, 0.36], [-0.1, 0], [-0.14, -0.36], [-0.02, -0.36]];
      ctx.beginPath();
      let started = false;
      for (const [x, y] of wing) {
        const q = project(at(p, R, [x, y, 0], s));
        if (!q) continue;
        if (started) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]);
        started = true;
      }
      ctx.closePath();
      ctx.globalAlpha = 0.75;
      ctx.fillStyle = f.colour;
      ctx.fill();
      ctx.globalAlpha = 1;
      ctx.strokeStyle = "#333";
      ctx.lineWidth = 1;
      ctx.stroke();
      // The flaps (vtol3d): a strip behind each half's trailing edge, turned by δ about y_B
      // (chord direction (−cos δ, 0, −sin δ) in B); right = +y_B (δ_r), left = −y_B (δ_l).
      const flaps = f.flaps ? f.flaps[k] : null;
      if (flaps) {
        const halves = [[[-0.14, 0.36], [-0.1, 0.02]], [[-0.1, -0.02], [-0.14, -0.36]]];
        halves.forEach((edge, i) => {
          const d = flaps[i], c = 0.06;
          const back = [-c * Math.cos(d), 0, -c * Math.sin(d)];
          const pts = [
            [edge[0][0], edge[0][1], 0], [edge[1][0], edge[1][1], 0],
            [edge[1][0] + back[0], edge[1][1], back[2]], [edge[0][0] + back[0], edge[0][1], back[2]],
          ].map((b) => project(at(p, R, b, s)));
          if (pts.some((q) => !q)) return;
          ctx.beginPath();
          pts.forEach((q, j) => (j ? ctx.lineTo(q[0], q[1]) : ctx.moveTo(q[0], q[1])));
          ctx.closePath();
          ctx.fillStyle = "#555";
          ctx.fill();
        });
      }
    } else {
      // X-frame: arms from the centre to the hubs, the front pair (+x_B) dark.
      v.rotors_b.forEach((hub) => {
        ctx.beginPath();
        segment(p, at(p, R, hub, s));
        ctx.strokeStyle = hub[0] > 0 ? "#222" : f.colour;
        ctx.lineWidth = 3;
        ctx.stroke();
      });
      dot(p, 3, f.colour, false);
    }
    // Rotor discs (far first) with their thrust as an arrow along the thrust axis.
    const hubs = v.rotors_b.map((hub, i) => ({ i, c: at(p, R, hub, s) }));
    hubs.forEach((h) => { h.d = toCam(h.c[0], h.c[1], h.c[2], [0, 0, 0])[2]; });
    hubs.sort((a, b) => b.d - a.d);
    for (const { i, c } of hubs) {
      ctx.beginPath();
      circlePath(c, w1, w2, v.rotor_radius * s, 20);
      ctx.fillStyle = "rgba(120,130,140,0.28)";
      ctx.fill();
      ctx.strokeStyle = f.colour;
      ctx.lineWidth = 1.5;
      ctx.stroke();
      if (thrust) {
        ctx.beginPath();
        segment(c, at(c, R, axis, (0.12 * s * thrust[i]) / tmax));
        ctx.strokeStyle = "#e07b00";
        ctx.lineWidth = 2;
        ctx.stroke();
      }
    }
    if (view.axes) drawAxes(p, R, s);
  }

  // A filled disc of `radius` px at world point p, optionally with a white outline.
  function dot(p, radius, colour, outline) {
    const q = project(p);
    if (!q) return;
    ctx.beginPath();
    ctx.arc(q[0], q[1], radius, 0, 2 * Math.PI);
    ctx.fillStyle = colour;
    ctx.fill();
    if (outline) {
      ctx.strokeStyle = "#fff";
      ctx.lineWidth = 2;
      ctx.stroke();
    }
  }

  function drawAxes(p, R, s) {
    [[[1, 0, 0], "#d33"], [[0, 1, 0], "#2a2"], [[0, 0, 1], "#33c"]].forEach(([e, col]) => {
      ctx.beginPath();
      segment(p, at(p, R, e, 0.1 * s));
      ctx.strokeStyle = col;
      ctx.lineWidth = 2;
      ctx.stroke();
    });
  }

  function drawScaleNote() {
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillStyle = "#6b7378";
    ctx.fillText(`vehicles drawn ${view.scale}× life size · grid 1 m`, 8, 16);
  }

  // ---------------------------------------------------------------- panel
  function fmt(x, digits) {
    return x === undefined || x === null ? "–" : Number(x).toFixed(digits);
  }
  function endText(f) {
    const tEnd = f.t[f.n - 1];
    if (f.completion_time !== null && f.completion_time !== undefined) return `success at ${fmt(f.completion_time, 3)} s`;
    return `${f.end || "ends"} at ${fmt(tEnd, 3)} s`;
  }
  function escapeHtml(s) {
    return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);
  }

  function buildLegend() {
    const box = $("legend");
    box.innerHTML = flights.map((f, i) => `<div class="flight" data-i="${i}">
      <span class="swatch${f.reference ? " dashed" : ""}" style="background:${f.colour};color:${f.colour}"></span>
      <span><span class="name">${escapeHtml(f.label)}</span> <span class="muted">${escapeHtml(endText(f))}</span><br>
      <span class="desc">${escapeHtml(f.description)}</span></span></div>`).join("");
    box.querySelectorAll(".flight").forEach((el) => el.addEventListener("click", () => {
      view.selected = Number(el.dataset.i);
      dirty = true;
    }));
    const stops = [0, 0.25, 0.5, 0.75, 1].map((u) => `${rampColour(u)} ${u * 100}%`).join(",");
    $("speed-legend").innerHTML = `<div class="bar" style="background:linear-gradient(90deg,${stops})"></div>
      <div class="ticks"><span>0</span><span>${fmt(vmax / 2, 1)}</span><span>${fmt(vmax, 1)}</span></div>`;
  }

  let panelKey = "";
  function updatePanel() {
    const sel = flights[view.selected];
    const key = `${view.selected}|${flights.map((f) => f.k).join(",")}|${view.colour}`;
    $("clock").textContent = `t = ${view.t.toFixed(3)} s`;
    const slider = $("time");
    if (document.activeElement !== slider) slider.value = String(view.t);
    $("play").textContent = view.playing ? "|| pause" : "▶ play";
    $("speed-legend-box").hidden = view.colour !== "speed";
    if (key === panelKey) return;
    panelKey = key;
    document.querySelectorAll("#legend .flight").forEach((el) => {
      el.classList.toggle("selected", Number(el.dataset.i) === view.selected);
    });
    const k = sel.k, rows = [];
    rows.push(`<tr><td>flight</td><td colspan="2">${escapeHtml(sel.label)}</td></tr>`);
    rows.push(`<tr><td>t</td><td colspan="2">${fmt(sel.t[k], 3)} s (sample ${k} of ${sel.n - 1})</td></tr>`);
    rows.push(`<tr><td>speed</td><td colspan="2">${fmt(sel.speed[k], 2)} m/s</td></tr>`);
    if (sel.omega_b) {
      const w = sel.omega_b[k];
      rows.push(`<tr><td>body rates</td><td colspan="2">${w.map((x) => fmt(x, 2)).join(", ")} rad/s</td></tr>`);
    }
    const c = sel.course !== null && sel.course !== undefined ? courses[sel.course] : null;
    if (sel.reached) {
      const r = sel.reached[k];
      const nT = c ? c.n_targets : null;
      if (c) {
        const target = r < c.n_targets ? `target ${r + 1} of ${c.n_targets} at (${c.waypoints[r].map((x) => fmt(x, 2)).join(", ")})` : "all reached";
        rows.push(`<tr><td>target</td><td colspan="2">${target}</td></tr>`);
      }
      rows.push(`<tr><td>reached</td><td colspan="2">${r}${nT ? ` of ${nT}` : ""}</td></tr>`);
    }
    if (sel.progress) {
      const pr = sel.progress[k];
      const pct = c ? ` (${fmt((100 * pr) / c.path_length, 1)} %)` : "";
      rows.push(`<tr><td>progress</td><td colspan="2">${fmt(pr, 2)} m${c ? ` of ${fmt(c.path_length, 2)} m` : ""}${pct}</td></tr>`);
    }
    if (sel.return_so_far) rows.push(`<tr><td>reward so far</td><td colspan="2">${fmt(sel.return_so_far[k], 3)}</td></tr>`);
    if (sel.rotors) {
      const ro = sel.rotors, cmd = ro.command[k], th = ro.thrust[k];
      rows.push(`<tr><th>rotor</th><th>${escapeHtml(ro.command_name)}</th><th>thrust [N]</th></tr>`);
      cmd.forEach((x, i) => {
        const a = Math.max(0, Math.min(1, x / ro.command_max)), b = Math.max(0, Math.min(1, th[i] / ro.thrust_max));
        rows.push(`<tr><td>${i + 1}</td>
          <td><div class="meter" title="${fmt(x, 1)}"><span style="width:${(100 * a).toFixed(1)}%"></span></div>${fmt(x, ro.command_max > 100 ? 0 : 3)}</td>
          <td><div class="meter thrust" title="${fmt(th[i], 4)}"><span style="width:${(100 * b).toFixed(1)}%"></span></div>${fmt(th[i], 4)}</td></tr>`);
      });
    }
    if (view.t >= sel.t[sel.n - 1]) rows.push(`<tr><td>status</td><td colspan="2">${escapeHtml(endText(sel))}</td></tr>`);
    $("telemetry").innerHTML = `<table>${rows.join("")}</table>`;
    const cmp = flights.map((f) => {
      const fc = f.course !== null && f.course !== undefined ? courses[f.course] : null;
      const prog = f.progress ? `${fmt(f.progress[f.k], 2)} m` : "–";
      const reached = f.reached ? `${f.reached[f.k]}${fc ? "/" + fc.n_targets : ""}` : "–";
      return `<tr><td><span style="color:${f.colour}">■</span> ${escapeHtml(f.label)}</td><td>${prog}</td><td>${reached}</td><td>${fmt(f.speed[f.k], 2)}</td></tr>`;
    });
    $("compare").innerHTML = `<table><tr><th>flight</th><th>progress</th><th>reached</th><th>m/s</th></tr>${cmp.join("")}</table>`;
  }

  writeState = () => {
    const out = {
      ready: frames > 0, frames, t: view.t, t_start: T0, t_end: T1, playing: view.playing,
      selected: view.selected, follow: view.follow, colour: view.colour,
      camera: { target: view.target.slice(), yaw: view.yaw, pitch: view.pitch, dist: view.dist },
      flights: flights.map((f) => ({ label: f.label, k: f.k, x_w: f.here.slice(), last_x_w: f.x_w[f.n - 1] })),
      errors,
    };
    if (bench.seconds > 0) out.bench = benchResult();
    $("state").textContent = JSON.stringify(out);
    if (frames > 0) document.body.dataset.ready = "1";
  };

  // ---------------------------------------------------------------- controls
  function setTime(t) {
    view.t = Math.max(T0, Math.min(T1, t));
    dirty = true;
  }
  function step(dir) {
    const f = flights[view.selected];
    view.playing = false;
    const k = sampleIndex(f, view.t);
    if (dir > 0) setTime(k + 1 < f.n ? f.t[k + 1] : T1);
    else setTime(view.t > f.t[k] ? f.t[k] : k > 0 ? f.t[k - 1] : T0);
  }
  function togglePlay() {
    if (!view.playing && view.t >= T1) view.t = T0;
    view.playing = !view.playing;
    dirty = true;
  }
  function changeRate(dir) {
    const sel = $("rate"), i = Math.max(0, Math.min(sel.options.length - 1, sel.selectedIndex + dir));
    sel.selectedIndex = i;
    view.rate = Number(sel.value);
  }
  function syncInputs() {
    $("follow").checked = view.follow;
    $("axes").checked = view.axes;
    $("future").checked = view.future;
    $("colour").value = view.colour;
    $("scale").value = String(view.scale);
    dirty = true;
  }

  const slider = $("time");
  slider.min = String(T0);
  slider.max = String(T1);
  slider.addEventListener("input", () => setTime(Number(slider.value)));
  $("play").addEventListener("click", togglePlay);
  $("back").addEventListener("click", () => step(-1));
  $("fwd").addEventListener("click", () => step(1));
  $("rate").addEventListener("change", () => { view.rate = Number($("rate").value); });
  $("follow").addEventListener("change", (e) => { view.follow = e.target.checked; dirty = true; });
  $("axes").addEventListener("change", (e) => { view.axes = e.target.checked; dirty = true; });
  $("future").addEventListener("change", (e) => { view.future = e.target.checked; dirty = true; });
  $("colour").addEventListener("change", (e) => { view.colour = e.target.value; dirty = true; });
  $("scale").addEventListener("input", (e) => { view.scale = Number(e.target.value); dirty = true; });
  $("reset").addEventListener("click", () => { view.follow = false; syncInputs(); fitView(); });

  document.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== "range" && e.target.type !== "checkbox") return;
    const keys = {
      " ": togglePlay, ArrowRight: () => step(1), ".": () => step(1), ArrowLeft: () => step(-1), ",": () => step(-1),
      Home: () => setTime(T0), End: () => setTime(T1), "+": () => changeRate(1), "-": () => changeRate(-1),
      f: () => { view.follow = !view.follow; syncInputs(); }, b: () => { view.axes = !view.axes; syncInputs(); },
      r: () => { view.follow = false; syncInputs(); fitView(); },
    };
    const action = keys[e.key.length === 1 ? e.key.toLowerCase() : e.key] || keys[e.key];
    if (action) {
      e.preventDefault();
      action();
    }
  });

  // Orbit (drag), pan (shift- or right-drag), zoom (wheel).
  let drag = null;
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointerdown", (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
    canvas.setPointerCapture(e.pointerId);
    canvas.focus();
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) {
      const m = (2 * view.dist * Math.tan(view.fov / 2)) / height;
      view.follow = false;
      syncInputs();
      view.target = view.target.map((v, i) => v - m * (dx * cam.r[i] - dy * cam.u[i]));
    } else {
      view.yaw -= dx * 0.008;
      view.pitch = Math.max(-1.55, Math.min(1.55, view.pitch + dy * 0.008));
    }
    dirty = true;
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    view.dist = Math.max(0.2, view.dist * Math.exp(e.deltaY * 0.0015));
    dirty = true;
  }, { passive: false });

  function resize() {
    const box = canvas.parentElement.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    width = Math.max(1, box.width);
    height = Math.max(1, box.height);
    for (const c of [canvas, layers.base, layers.trail]) {
      c.width = Math.round(width * dpr);
      c.height = Math.round(height * dpr);
    }
    layers.camKey = "";
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    dirty = true;
  }
  window.addEventListener("resize", resize);

  // URL parameters after '#': t=end|SECONDS, play=1, follow=1, axes=1, colour=speed|flight,
  // select=I, bench=SECONDS (play in a loop and measure the frame rate).
  function applyHash() {
    const params = new Map(location.hash.slice(1).split("&").filter(Boolean).map((kv) => {
      const i = kv.indexOf("=");
      return i < 0 ? [kv, "1"] : [kv.slice(0, i), decodeURIComponent(kv.slice(i + 1))];
    }));
    if (params.has("t")) setTime(params.get("t") === "end" ? T1 : Number(params.get("t")) || T0);
    if (params.has("select")) view.selected = Math.max(0, Math.min(flights.length - 1, Number(params.get("select")) || 0));
    if (params.has("follow")) view.follow = params.get("follow") === "1";
    if (params.has("axes")) view.axes = params.get("axes") === "1";
    if (params.has("colour") && ["speed", "flight"].includes(params.get("colour"))) view.colour = params.get("colour");
    if (params.has("play")) view.playing = params.get("play") === "1";
    if (params.has("bench")) {
      bench.seconds = Math.max(0.5, Number(params.get("bench")) || 5);
      view.playing = true;
    }
    syncInputs();
  }
  window.addEventListener("hashchange", applyHash);

  function benchResult() {
    const iv = bench.intervals.slice().sort((a, b) => a - b);
    const total = bench.intervals.reduce((a, b) => a + b, 0);
    const pick = (q) => (iv.length ? iv[Math.min(iv.length - 1, Math.floor(q * iv.length))] : null);
    const draws = bench.drawMs.slice().sort((a, b) => a - b);
    return {
      seconds: bench.seconds, done: bench.done, frames: iv.length,
      fps: total > 0 ? (1000 * iv.length) / total : null,
      interval_ms_median: pick(0.5), interval_ms_p95: pick(0.95), interval_ms_max: iv.length ? iv[iv.length - 1] : null,
      draw_ms_median: draws.length ? draws[Math.floor(draws.length / 2)] : null,
      points: flights.reduce((a, f) => a + f.n, 0), flights: flights.length,
    };
  }

  function frame(ts) {
    try {
      if (lastTs !== null && view.playing) {
        let t = view.t + ((ts - lastTs) / 1000) * view.rate;
        if (t >= T1) {
          if (bench.seconds > 0 && !bench.done) t = T0 + ((t - T0) % Math.max(T1 - T0, 1e-9));
          else { t = T1; view.playing = false; }
        }
        view.t = t;
        dirty = true;
      }
      if (bench.seconds > 0 && !bench.done) {
        if (bench.start === null) bench.start = ts;
        else bench.intervals.push(ts - bench.last);
        bench.last = ts;
        if (ts - bench.start >= 1000 * bench.seconds) {
          bench.done = true;
          view.playing = false;
          dirty = true;
        }
      }
      lastTs = ts;
      if (dirty) {
        draw();
        // While playing, the panel follows at 10 Hz: its layout costs more than a frame.
        if (!view.playing || ts - lastPanel >= 100) {
          updatePanel();
          lastPanel = ts;
        }
        writeState();
      }
    } catch (e) {
      reportError(`${e && e.stack ? e.stack : e}`);
    }
    requestAnimationFrame(frame);
  }

  $("title").textContent = document.title;
  buildLegend();
  resize();
  fitView();
  applyHash();
  // The first frame is drawn at once, so that the ready flag means "drawn".
  draw();
  updatePanel();
  writeState();
  requestAnimationFrame(frame);
}
