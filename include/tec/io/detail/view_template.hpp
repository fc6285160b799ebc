#pragma once
/// \file
/// Generated from tec/io/view_template.html by cmake/embed_view_template.cmake: edit the
/// page, then regenerate (see that script). Not a public header.

#include <string_view>

namespace tec::detail {

inline constexpr std::string_view view_template = R"tecview(<!DOCTYPE html>
<!-- tec run viewer (tec/io/view.hpp). Part of tec, same licence as the library. The writer
     replaces the data marker below with the run's JSON; base64 arrays are little-endian. -->
<html lang="en">
<head>
<meta charset="utf-8">
<title>tec view</title>
<style>
  html, body { margin: 0; height: 100%; font: 13px/1.35 system-ui, sans-serif; color: #222; background: #fafafa; }
  #app { display: flex; height: 100%; }
  #view { flex: 1; position: relative; min-width: 200px; }
  #gl { width: 100%; height: 100%; display: block; background: #fff; cursor: grab; }
  #panel { width: 330px; overflow-y: auto; padding: 8px 10px; border-left: 1px solid #ccc; box-sizing: border-box; }
  h1 { font-size: 15px; margin: 0 0 4px; }
  h2 { font-size: 13px; margin: 10px 0 3px; }
  .note { color: #8a4b00; margin: 2px 0; }
  table { border-collapse: collapse; width: 100%; }
  td, th { text-align: left; padding: 1px 4px; border-bottom: 1px solid #e4e4e4; vertical-align: top; }
  .met { color: #17702b; } .unmet { color: #b3261e; }
  #controls { display: flex; align-items: center; gap: 6px; }
  #tick { flex: 1; }
  #legend canvas { width: 100%; height: 14px; display: block; border: 1px solid #999; }
  #legendLabels { display: flex; justify-content: space-between; }
  #pick { white-space: pre; font-family: ui-monospace, monospace; font-size: 12px; }
  .series canvas { width: 100%; height: 60px; display: block; background: #fff; border: 1px solid #ddd; }
  #help { color: #666; font-size: 12px; }
</style>
</head>
<body>
<div id="app">
  <div id="view"><canvas id="gl"></canvas></div>
  <div id="panel">
    <h1 id="title"></h1>
    <div id="notes"></div>
    <h2>Colour</h2>
    <select id="field"></select>
    <div id="legend"><canvas id="legendBar" width="256" height="1"></canvas>
      <div id="legendLabels"><span id="legendLo"></span><span id="legendHi"></span></div>
      <div id="legendInfo"></div></div>
    <h2>Time</h2>
    <div id="controls"><button id="play" type="button">play</button>
      <input id="tick" type="range" min="0" max="0" value="0" step="1"></div>
    <div id="tickLabel"></div>
    <h2>Picked point</h2>
    <div id="pick">click a point</div>
    <div id="seriesBox"></div>
    <h2 id="goalsHead">Goals</h2>
    <table id="goals"></table>
    <h2 id="paramsHead">Parameters</h2>
    <table id="params"></table>
    <h2>Controls</h2>
    <div id="help">left drag: orbit · right drag or shift+drag: pan · wheel: zoom · click: pick · space: play/pause</div>
  </div>
</div>
<script>
"use strict";
const TEC = /*TEC_VIEW_DATA*/null;

// ---- data -------------------------------------------------------------------------------
function bytesOf(b64) {
  const s = atob(b64), out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
  return out.buffer;
}
const f32 = (b64) => new Float32Array(bytesOf(b64));
const D = TEC;
const N = D.points;
const P = f32(D.positions);
for (const f of D.fields) {
  const raw = f.type === "uint16" ? new Uint16Array(bytesOf(f.data)) : new Float32Array(bytesOf(f.data));
  const scale = f.type === "uint16" ? (f.hi - f.lo) / 65535 : 1, offset = f.type === "uint16" ? f.lo : 0;
  f.frame = (k, i) => offset + scale * raw[k * N + i];
  f.frameAt = (tick) => {  // the last stored frame at or before `tick`
    let k = 0;
    while (k + 1 < f.ticks.length && f.ticks[k + 1] <= tick) ++k;
    return k;
  };
}
for (const t of D.tracks) t.xyz = f32(t.positions);
for (const l of D.lines) { l.a = f32(l.from); l.b = f32(l.to); }
for (const p of D.poses) { p.xyz = f32(p.positions); p.R = f32(p.rotations); }
for (const s of D.series) s.v = f32(s.values);

// ---- the scene's extent ----------------------------------------------------------------
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (let i = 0; i < N; ++i)
  for (let c = 0; c < 3; ++c) { lo[c] = Math.min(lo[c], P[3 * i + c]); hi[c] = Math.max(hi[c], P[3 * i + c]); }
const center = [0, 1, 2].map((c) => 0.5 * (lo[c] + hi[c]));
const radius = Math.max(1e-9, 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
// a point's diameter: about the spacing of N points spread over a surface of area 2 radius^2
const pointSize = D.pointSize > 0 ? D.pointSize : 1.3 * Math.sqrt((2 * radius * radius) / Math.max(1, N));

// ---- colour ramp (blue, cyan, yellow, red: as the examples' PLYs) ----------------------
const STOPS = [[40, 60, 200], [40, 200, 220], [240, 220, 40], [220, 30, 30]];
function ramp(t) {
  t = Math.min(1, Math.max(0, t));
  const x = t * 3, k = Math.min(2, Math.floor(x)), f = x - k;
  return [0, 1, 2].map((c) => (STOPS[k][c] + f * (STOPS[k + 1][c] - STOPS[k][c])) / 255);
}
function hexColor(h) { return [1, 3, 5].map((k) => parseInt(h.substr(k, 2), 16) / 255); }

// ---- small matrix helpers (column-major 4x4) --------------------------------------------
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
function lookAt(eye, at, up) {
  const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x);
  return [x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0, -dot(x, eye), -dot(y, eye), -dot(z, eye), 1];
}
function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), nf = 1 / (near - far);
  return [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0];
}
function mul(a, b) {
  const o = new Array(16).fill(0);
  for (let c = 0; c < 4; ++c) for (let r = 0; r < 4; ++r) for (let k = 0; k < 4; ++k) o[4 * c + r] += a[4 * k + r] * b[4 * c + k];
  return o;
}

// ---- camera: orbit about a target, z up ---------------------------------------------------
const FOV = (45 * Math.PI) / 180;
const cam = { target: center.slice(), dist: 2.6 * radius, yaw: (D.camera.yaw * Math.PI) / 180, pitch: (D.camera.pitch * Math.PI) / 180 };
function eyeOf() {
  const cp = Math.cos(cam.pitch);
  return [cam.target[0] + cam.dist * cp * Math.cos(cam.yaw), cam.target[1] + cam.dist * cp * Math.sin(cam.yaw), cam.target[2] + cam.dist * Math.sin(cam.pitch)];
}

// ---- WebGL ----------------------------------------------------------------------------------
const canvas = document.getElementById("gl");
const gl = canvas.getContext("webgl", { antialias: true, preserveDrawingBuffer: true });
if (!gl) throw new Error("tec view: this browser has no WebGL");
function shader(type, src) {
  const s = gl.createShader(type);
  gl.shaderSource(s, src);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error("tec view: shader: " + gl.getShaderInfoLog(s));
  return s;
}
function program(vs, fs) {
  const p = gl.createProgram();
  gl.attachShader(p, shader(gl.VERTEX_SHADER, vs));
  gl.attachShader(p, shader(gl.FRAGMENT_SHADER, fs));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error("tec view: link: " + gl.getProgramInfoLog(p));
  return p;
}
// Points: a size in metres turned into pixels by the perspective; round, lightly shaded.
const pointProg = program(
  `attribute vec3 pos; attribute vec3 col; uniform mat4 mvp; uniform float size; uniform float scale; varying vec3 c;
   void main() { gl_Position = mvp * vec4(pos, 1.0); gl_PointSize = max(2.0, size * scale / gl_Position.w); c = col; }`,
  `precision mediump float; varying vec3 c;
   void main() { vec2 d = 2.0 * gl_PointCoord - 1.0; float r = dot(d, d); if (r > 1.0) discard;
                 gl_FragColor = vec4(c * (1.0 - 0.25 * r), 1.0); }`);
// Lines: one colour per draw, lifted towards the eye by `lift` metres so that a path on the
// surface is not buried in the points' discs.
const lineProg = program(
  `attribute vec3 pos; uniform mat4 mvp; uniform vec3 eye; uniform float lift;
   void main() { gl_Position = mvp * vec4(pos + lift * normalize(eye - pos), 1.0); }`,
  `precision mediump float; uniform vec3 color; uniform float alpha;
   void main() { gl_FragColor = vec4(color, alpha); }`);
const loc = {
  pPos: gl.getAttribLocation(pointProg, "pos"), pCol: gl.getAttribLocation(pointProg, "col"),
  pMvp: gl.getUniformLocation(pointProg, "mvp"), pSize: gl.getUniformLocation(pointProg, "size"),
  pScale: gl.getUniformLocation(pointProg, "scale"),
  lPos: gl.getAttribLocation(lineProg, "pos"), lMvp: gl.getUniformLocation(lineProg, "mvp"),
  lColor: gl.getUniformLocation(lineProg, "color"), lEye: gl.getUniformLocation(lineProg, "eye"),
  lLift: gl.getUniformLocation(lineProg, "lift"), lAlpha: gl.getUniformLocation(lineProg, "alpha"),
};
function useLines(color, alpha) {
  gl.useProgram(lineProg);
  gl.uniformMatrix4fv(loc.lMvp, false, mvp);
  gl.uniform3fv(loc.lEye, eyeOf());
  gl.uniform1f(loc.lLift, 0.75 * pointSize);
  gl.uniform1f(loc.lAlpha, alpha);
  gl.uniform3fv(loc.lColor, color);
}
function buffer(data, usage) {
  const b = gl.createBuffer();
  gl.bindBuffer(gl.ARRAY_BUFFER, b);
  gl.bufferData(gl.ARRAY_BUFFER, data, usage || gl.STATIC_DRAW);
  return b;
}
const posBuf = buffer(P);
const colors = new Float32Array(3 * N);
const colBuf = buffer(colors, gl.DYNAMIC_DRAW);
for (const t of D.tracks) t.buf = buffer(t.xyz);
const scratch = buffer(new Float32Array(64), gl.DYNAMIC_DRAW);  // small per-frame geometry

// ---- state ------------------------------------------------------------------------------
const state = { field: 0, tick: 0, playing: false, picked: -1 };
if (D.initialField) state.field = Math.max(0, D.fields.findIndex((f) => f.name === D.initialField));

function recolor() {
  const f = D.fields[state.field];
  if (!f) { colors.fill(0.6); }
  else {
    const k = f.frameAt(state.tick), span = f.hi - f.lo;
    for (let i = 0; i < N; ++i) {
      const c = ramp(span > 0 ? (f.frame(k, i) - f.lo) / span : 0);
      colors[3 * i] = c[0]; colors[3 * i + 1] = c[1]; colors[3 * i + 2] = c[2];
    }
  }
  gl.bindBuffer(gl.ARRAY_BUFFER, colBuf);
  gl.bufferSubData(gl.ARRAY_BUFFER, 0, colors);
}

function sampleAt(arr, firstTick, stride, tick) {  // index of the sample at `tick` (clamped), -1 if none
  const n = Math.floor(arr.length / stride);
  if (n === 0 || tick < firstTick) return -1;
  return Math.min(n - 1, tick - firstTick);
}

let mvp = null;
function drawScratch(vertices, mode, color) {
  useLines(color, 1);
  gl.bindBuffer(gl.ARRAY_BUFFER, scratch);
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(vertices), gl.DYNAMIC_DRAW);
  gl.enableVertexAttribArray(loc.lPos);
  gl.vertexAttribPointer(loc.lPos, 3, gl.FLOAT, false, 0, 0);
  gl.drawArrays(mode, 0, vertices.length / 3);
}
function drawMarkers(vertices, color, sizeFactor) {  // fat points drawn over everything
  gl.useProgram(pointProg);
  gl.uniformMatrix4fv(loc.pMvp, false, mvp);
  gl.uniform1f(loc.pSize, sizeFactor * pointSize);
  gl.bindBuffer(gl.ARRAY_BUFFER, scratch);
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(vertices), gl.DYNAMIC_DRAW);
  gl.enableVertexAttribArray(loc.pPos);
  gl.vertexAttribPointer(loc.pPos, 3, gl.FLOAT, false, 0, 0);
  gl.disableVertexAttribArray(loc.pCol);
  gl.vertexAttrib3fv(loc.pCol, color);
  gl.drawArrays(gl.POINTS, 0, vertices.length / 3);
}

function draw() {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  gl.viewport(0, 0, w, h);
  gl.clearColor(1, 1, 1, 1);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.enable(gl.DEPTH_TEST);
  const near = Math.max(1e-6, cam.dist - 4 * radius, cam.dist * 1e-3), far = cam.dist + 4 * radius;
  mvp = mul(perspective(FOV, w / h, near, far), lookAt(eyeOf(), cam.target, [0, 0, 1]));
  // the cloud
  gl.useProgram(pointProg);
  gl.uniformMatrix4fv(loc.pMvp, false, mvp);
  gl.uniform1f(loc.pSize, pointSize);
  gl.uniform1f(loc.pScale, h / (2 * Math.tan(FOV / 2)));
  gl.bindBuffer(gl.ARRAY_BUFFER, posBuf);
  gl.enableVertexAttribArray(loc.pPos);
  gl.vertexAttribPointer(loc.pPos, 3, gl.FLOAT, false, 0, 0);
  gl.bindBuffer(gl.ARRAY_BUFFER, colBuf);
  gl.enableVertexAttribArray(loc.pCol);
  gl.vertexAttribPointer(loc.pCol, 3, gl.FLOAT, false, 0, 0);
  gl.drawArrays(gl.POINTS, 0, N);
  // trajectories up to the current tick, and the agent now
  // (the hidden parts once more, faint, over everything: a path behind the object shows)
  const heads = [];
  gl.disableVertexAttribArray(loc.pCol);
  for (const pass of [0, 1]) {
    if (pass === 1) { gl.disable(gl.DEPTH_TEST); gl.enable(gl.BLEND); gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA); }
    for (const t of D.tracks) {
      const k = sampleAt(t.xyz, t.firstTick, 3, state.tick);
      if (k < 0) continue;
      useLines(hexColor(t.color), pass === 0 ? 1 : 0.18);
      gl.bindBuffer(gl.ARRAY_BUFFER, t.buf);
      gl.enableVertexAttribArray(loc.lPos);
      gl.vertexAttribPointer(loc.lPos, 3, gl.FLOAT, false, 0, 0);
      if (k > 0) gl.drawArrays(gl.LINE_STRIP, 0, k + 1);
      if (pass === 0) heads.push([t.xyz[3 * k], t.xyz[3 * k + 1], t.xyz[3 * k + 2], hexColor(t.color)]);
    }
  }
  gl.disable(gl.BLEND);
  gl.enable(gl.DEPTH_TEST);
  for (const l of D.lines) {
    const k = sampleAt(l.a, l.firstTick, 3, state.tick);
    if (k >= 0) drawScratch([...l.a.subarray(3 * k, 3 * k + 3), ...l.b.subarray(3 * k, 3 * k + 3)], gl.LINES, hexColor(l.color));
  }
  for (const p of D.poses) {
    const k = sampleAt(p.xyz, p.firstTick, 3, state.tick);
    if (k < 0) continue;
    const o = [p.xyz[3 * k], p.xyz[3 * k + 1], p.xyz[3 * k + 2]];
    const axisColor = [[0.85, 0.1, 0.1], [0.1, 0.65, 0.1], [0.1, 0.2, 0.9]];
    for (let a = 0; a < 3; ++a) {
      const e = [0, 1, 2].map((c) => o[c] + p.axisLength * p.R[9 * k + 3 * a + c]);
      drawScratch([...o, ...e], gl.LINES, axisColor[a]);
    }
  }
  gl.disable(gl.DEPTH_TEST);
  for (const hd of heads) { drawMarkers(hd.slice(0, 3), [0, 0, 0], 3.2); drawMarkers(hd.slice(0, 3), hd[3], 2.4); }
  if (state.picked >= 0) {
    const q = Array.from(P.subarray(3 * state.picked, 3 * state.picked + 3));
    drawMarkers(q, [0, 0, 0], 2.6);
    drawMarkers(q, [1, 1, 1], 1.4);
  }
}
let pending = false;
function redraw() {
  if (pending) return;
  pending = true;
  requestAnimationFrame(() => { pending = false; draw(); document.documentElement.dataset.tecFrames = String(++framesDrawn); });
}
let framesDrawn = 0;

// ---- panel ------------------------------------------------------------------------------
const $ = (id) => document.getElementById(id);
const fmt = (v) => (v === null || v === undefined || Number.isNaN(v) ? "–" : Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(3) : v.toPrecision(4));
const unitOf = (u) => (u ? " " + u : "");
$("title").textContent = D.title;
document.title = D.title + " – tec view";
for (const n of D.notes) { const d = document.createElement("div"); d.className = "note"; d.textContent = n; $("notes").appendChild(d); }
D.fields.forEach((f, i) => { const o = document.createElement("option"); o.value = String(i); o.textContent = f.name + (f.ticks.length > 1 ? " (over time)" : ""); $("field").appendChild(o); });
$("field").value = String(state.field);
{
  const ctx = $("legendBar").getContext("2d"), img = ctx.createImageData(256, 1);
  for (let x = 0; x < 256; ++x) { const c = ramp(x / 255); img.data.set([255 * c[0], 255 * c[1], 255 * c[2], 255], 4 * x); }
  ctx.putImageData(img, 0, 0);
}
function legend() {
  const f = D.fields[state.field];
  if (!f) { $("legend").style.display = "none"; return; }
  $("legendLo").textContent = fmt(f.lo) + unitOf(f.unit);
  $("legendHi").textContent = fmt(f.hi) + unitOf(f.unit);
  const prec = f.type === "uint16" ? "uint16, step " + fmt((f.hi - f.lo) / 65535) + unitOf(f.unit) : "float32";
  const frames = f.ticks.length > 1 ? f.ticks.length + " frames, ticks " + f.ticks[0] + ".." + f.ticks[f.ticks.length - 1] : "static";
  $("legendInfo").textContent = f.name + unitOf(f.unit ? "[" + f.unit + "]" : "") + " · " + frames + " · " + prec;
}
$("tick").max = String(D.ticks);
function tickLabel() {
  let s = "tick " + state.tick + " / " + D.ticks;
  if (D.secondsPerTick > 0) s += "  (t = " + (state.tick * D.secondsPerTick).toFixed(2) + " s)";
  const f = D.fields[state.field];
  if (f && f.ticks.length > 1) s += " · frame at tick " + f.ticks[f.frameAt(state.tick)];
  $("tickLabel").textContent = s;
}
function pickText() {
  const i = state.picked;
  if (i < 0) { $("pick").textContent = "click a point"; return; }
  const lines = ["point " + i, "x, y, z = " + [0, 1, 2].map((c) => fmt(P[3 * i + c])).join(", ") + " m"];
  for (const f of D.fields) lines.push(f.name + " = " + fmt(f.frame(f.frameAt(state.tick), i)) + unitOf(f.unit));
  $("pick").textContent = lines.join("\n");
}
const charts = [];
for (const s of D.series) {
  const box = document.createElement("div"); box.className = "series";
  const head = document.createElement("h2"); box.appendChild(head);
  const c = document.createElement("canvas"); c.width = 300; c.height = 60; box.appendChild(c);
  $("seriesBox").appendChild(box);
  let a = Infinity, b = -Infinity;
  for (const v of s.v) if (Number.isFinite(v)) { a = Math.min(a, v); b = Math.max(b, v); }
  charts.push({ s, head, c, a, b });
}
function drawCharts() {
  for (const ch of charts) {
    const { s, head, c } = ch, ctx = c.getContext("2d"), W = c.width, H = c.height;
    const a = ch.a, b = ch.b > ch.a ? ch.b : ch.a + 1, n = s.v.length, last = Math.max(1, D.ticks);
    ctx.clearRect(0, 0, W, H);
    ctx.strokeStyle = "#1f4fd0"; ctx.lineWidth = 1; ctx.beginPath();
    let open = false;
    for (let k = 0; k < n; ++k) {
      const v = s.v[k];
      if (!Number.isFinite(v)) { open = false; continue; }
      const x = ((s.firstTick + k) / last) * (W - 1), y = H - 3 - ((v - a) / (b - a)) * (H - 6);
      if (open) ctx.lineTo(x, y); else ctx.moveTo(x, y);
      open = true;
    }
    ctx.stroke();
    const x = (state.tick / last) * (W - 1);
    ctx.strokeStyle = "#b3261e"; ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, H); ctx.stroke();
    const k = sampleAt(s.v, s.firstTick, 1, state.tick);
    head.textContent = s.name + unitOf(s.unit ? "[" + s.unit + "]" : "") + ": " + (k >= 0 ? fmt(s.v[k]) : "–") +
      "  (range " + fmt(ch.a) + " .. " + fmt(ch.b) + ")";
  }
}
function table(id, headId, rows, head) {
  if (!rows.length) { $(id).style.display = "none"; $(headId).style.display = "none"; return; }
  const t = $(id);
  const tr = (cells, tag) => { const r = document.createElement("tr"); for (const c of cells) { const e = document.createElement(tag); e.textContent = c; r.appendChild(e); } t.appendChild(r); return r; };
  if (head) tr(head, "th");
  for (const r of rows) {
    const row = tr(r.slice(0, head ? head.length - (r.length > 3 ? 1 : 0) : r.length), "td");
    if (r.length > 3) { const e = document.createElement("td"); e.textContent = r[3] ? "met" : "not met"; e.className = r[3] ? "met" : "unmet"; row.appendChild(e); }
  }
}
table("params", "paramsHead", D.parameters, null);
table("goals", "goalsHead", D.goals, ["goal", "wanted", "measured", ""]);

function setTick(t) {
  state.tick = Math.max(0, Math.min(D.ticks, Math.round(t)));
  $("tick").value = String(state.tick);
  recolor(); tickLabel(); pickText(); drawCharts(); redraw();
}
function setField(i) { state.field = i; recolor(); legend(); tickLabel(); redraw(); }
$("tick").addEventListener("input", () => { state.playing = false; $("play").textContent = "play"; setTick(Number($("tick").value)); });
$("field").addEventListener("change", () => setField(Number($("field").value)));

// play: the whole run in about 20 s
let lastTime = 0, carry = 0;
function play(now) {
  if (!state.playing) return;
  if (lastTime) {
    carry += ((now - lastTime) / 1000) * Math.max(1, D.ticks / 20);
    const step = Math.floor(carry);
    if (step > 0) { carry -= step; setTick(state.tick + step); }
    if (state.tick >= D.ticks) { state.playing = false; $("play").textContent = "play"; }
  }
  lastTime = now;
  requestAnimationFrame(play);
}
function togglePlay() {
  state.playing = !state.playing && D.ticks > 0;
  $("play").textContent = state.playing ? "pause" : "play";
  if (state.playing) { if (state.tick >= D.ticks) setTick(0); lastTime = 0; carry = 0; requestAnimationFrame(play); }
}
$("play").addEventListener("click", togglePlay);
window.addEventListener("keydown", (e) => { if (e.code === "Space" && e.target.tagName !== "SELECT") { e.preventDefault(); togglePlay(); } });

// ---- mouse: orbit, pan, zoom, pick ---------------------------------------------------------
let drag = null;
canvas.addEventListener("contextmenu", (e) => e.preventDefault());
canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, x0: e.clientX, y0: e.clientY, pan: e.button === 2 || e.shiftKey }; });
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  if (drag.pan) {
    const eye = eyeOf(), f = norm(sub(cam.target, eye)), r = norm(cross(f, [0, 0, 1])), u = cross(r, f);
    const s = (2 * cam.dist * Math.tan(FOV / 2)) / Math.max(1, canvas.clientHeight);
    for (let c = 0; c < 3; ++c) cam.target[c] += s * (-dx * r[c] + dy * u[c]);
  } else {
    cam.yaw -= 0.008 * dx;
    cam.pitch = Math.max(-1.55, Math.min(1.55, cam.pitch + 0.008 * dy));
  }
  redraw();
});
window.addEventListener("mouseup", (e) => {
  if (drag && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) < 4 && e.target === canvas) pick(e);
  drag = null;
});
canvas.addEventListener("wheel", (e) => { e.preventDefault(); cam.dist *= Math.exp(0.0015 * e.deltaY); redraw(); }, { passive: false });

// The visible point nearest to the click: project every point, keep those within their drawn
// radius (at least 6 px) of the click, take the nearest to the eye.
function pick(e) {
  const rect = canvas.getBoundingClientRect();
  const mx = ((e.clientX - rect.left) / rect.width) * 2 - 1, my = 1 - ((e.clientY - rect.top) / rect.height) * 2;
  const scale = rect.height / (2 * Math.tan(FOV / 2));
  let best = -1, bestW = Infinity;
  for (let i = 0; i < N; ++i) {
    const x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2];
    const cw = mvp[3] * x + mvp[7] * y + mvp[11] * z + mvp[15];
    if (cw <= 0) continue;
    const cx = (mvp[0] * x + mvp[4] * y + mvp[8] * z + mvp[12]) / cw, cy = (mvp[1] * x + mvp[5] * y + mvp[9] * z + mvp[13]) / cw;
    const px = Math.hypot(((cx - mx) * rect.width) / 2, ((cy - my) * rect.height) / 2);
    const r = Math.max(6, (0.5 * pointSize * scale) / cw);
    if (px <= r && cw < bestW) { bestW = cw; best = i; }
  }
  state.picked = best;
  pickText();
  redraw();
}
window.addEventListener("resize", redraw);

legend();
setTick(0);
window.tecView = { state, setTick, setField, camera: cam, pick };  // for scripts and tests
document.documentElement.dataset.tecReady = "1";
</script>
</body>
</html>
)tecview";

}  // namespace tec::detail
