// The page of `rhythm web`: pointer events to the server, the live view, the controls.
"use strict";

const $ = (id) => document.getElementById(id);
const draw = $("demonstrate");
const dctx = draw.getContext("2d");
const HISTORY_S = 5;
let ws = null;
let pending = [];
let strokes = []; // the page's own recent pointer positions, for the drawing area
let ticks = []; // live view, newest last
let down = false;

function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onmessage = (e) => receive(JSON.parse(e.data));
  ws.onclose = () => {
    $("role").textContent = "disconnected; reconnecting…";
    setTimeout(connect, 1000);
  };
}

function send(message) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(message));
}

function reply(text, ok) {
  const li = document.createElement("li");
  li.textContent = `${new Date().toLocaleTimeString()} ${text}`;
  li.className = ok ? "ok" : "bad";
  const list = $("replies");
  list.prepend(li);
  while (list.children.length > 20) list.lastChild.remove();
}

function receive(m) {
  if (m.type === "hello" || m.type === "role") {
    $("role").textContent = m.role === "demonstrator" ? "you demonstrate" : "another page demonstrates; you watch";
    if (m.why) reply(m.why, false);
  } else if (m.type === "live") {
    for (const t of m.ticks) ticks.push(t);
    const newest = ticks.length ? ticks[ticks.length - 1].t : 0;
    while (ticks.length && ticks[0].t < newest - HISTORY_S) ticks.shift();
    const last = ticks[ticks.length - 1];
    if (last) {
      $("mode").textContent = last.mode;
      $("omega-now").textContent = last.omega === null ? "–" : `${last.omega.toFixed(3)} rad/s`;
      $("lock").textContent = last.locked ? "locked" : "not locked";
      $("lock").className = last.locked ? "locked" : "unlocked";
    }
  } else if (m.type === "status") {
    const s = m.status;
    if (!s) { $("link").textContent = `no status: ${m.error}`; return; }
    $("link").textContent = s.robot ? s.robot.link : "–";
    const faults = s.robot && s.robot.faults && s.robot.faults.length ? s.robot.faults.join(", ") : "";
    $("fault").textContent = faults ? `robot fault: ${faults}` : "";
  } else if (m.type === "reply") {
    reply(`${m.what}: ${m.code}${m.text ? " — " + m.text : ""}`, m.ok);
  } else if (m.type === "refused") {
    reply(m.why, false);
  }
}

// Pointer: every coalesced event with its own time stamp, x and y from the lower-left corner.
function point(e) {
  const r = draw.getBoundingClientRect();
  return [e.timeStamp, e.clientX - r.left, r.height - (e.clientY - r.top)];
}
function take(e) {
  const events = e.getCoalescedEvents ? e.getCoalescedEvents() : [];
  for (const c of (events.length ? events : [e])) {
    const p = point(c);
    pending.push(p);
    strokes.push([performance.now(), p[1], p[2]]);
  }
}
draw.addEventListener("pointerdown", (e) => {
  draw.setPointerCapture(e.pointerId);
  down = true;
  take(e);
  flush();
  e.preventDefault();
});
draw.addEventListener("pointermove", (e) => { if (down) { take(e); flush(); } });
for (const end of ["pointerup", "pointercancel"]) {
  draw.addEventListener(end, () => {
    if (!down) return;
    down = false;
    flush();
    send({ type: "up" });
    strokes.push(null);
  });
}
// Each event's samples go at once: the daemon interpolates between samples that have arrived.
function flush() {
  while (pending.length) send({ type: "pointer", samples: pending.splice(0, 64) });
}

// Controls: the server signs them; each reply is shown.
for (const mode of ["learn", "replay", "hold"]) {
  $(mode).addEventListener("click", () => send({ type: "mode", mode }));
}
for (const key of ["omega", "r", "g"]) {
  const slider = $(key);
  slider.addEventListener("input", () => { $(`${key}-value`).textContent = Number(slider.value).toFixed(2); });
  slider.addEventListener("change", () => send({ type: "set", [key]: Number(slider.value) }));
}

// Drawing.
function drawArea() {
  // The last 2 s while drawing; the last stroke stays until the next begins.
  const now = performance.now();
  while (down && strokes.length && (strokes[0] === null || strokes[0][0] < now - 2000)) strokes.shift();
  dctx.clearRect(0, 0, draw.width, draw.height);
  dctx.strokeStyle = "#4a7bd0";
  dctx.lineWidth = 2;
  dctx.beginPath();
  let pen = false;
  for (const s of strokes) {
    if (s === null) { pen = false; continue; }
    const [x, y] = [s[1], draw.height - s[2]];
    if (pen) dctx.lineTo(x, y); else dctx.moveTo(x, y);
    pen = true;
  }
  dctx.stroke();
}

function drawTrace() {
  const c = $("trace"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  if (!ticks.length) return;
  const t1 = ticks[ticks.length - 1].t, t0 = t1 - HISTORY_S;
  const half = c.height / 2;
  const X = (t) => ((t - t0) / HISTORY_S) * c.width;
  const Y = (dof, v) => dof * half + half / 2 - (v / 1.5) * (half / 2);
  g.strokeStyle = "#ddd";
  g.beginPath(); g.moveTo(0, half); g.lineTo(c.width, half); g.stroke();
  g.fillStyle = "#666";
  g.fillText("x", 4, 12); g.fillText("y", 4, half + 12);
  for (const [key, colour] of [["demo", "#4a7bd0"], ["y", "#e07020"]]) {
    g.strokeStyle = colour;
    g.lineWidth = 1.5;
    for (const dof of [0, 1]) {
      g.beginPath();
      let pen = false;
      for (const t of ticks) {
        const v = t[key] ? t[key][dof] : null;
        if (v === null || v === undefined) { pen = false; continue; }
        if (pen) g.lineTo(X(t.t), Y(dof, v)); else g.moveTo(X(t.t), Y(dof, v));
        pen = true;
      }
      g.stroke();
    }
  }
}

function drawArm() {
  const c = $("arm"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const last = [...ticks].reverse().find((t) => t.arm);
  const w = c.width / 2, scale = c.height / 0.4;
  // Side view: x forward to the right, z up; front view: y to the left of the robot, z up.
  const views = [
    { at: [w * 0.3, c.height * 0.35], p: (q) => [q[0], q[2]] },
    { at: [w + w * 0.7, c.height * 0.35], p: (q) => [-q[1] - 0.111, q[2]] },
  ];
  g.fillStyle = "#666";
  g.fillText("side", 4, 12); g.fillText("front", w + 4, 12);
  g.strokeStyle = "#eee"; g.beginPath(); g.moveTo(w, 0); g.lineTo(w, c.height); g.stroke();
  if (!last) { g.fillText("no joint state yet", 4, 28); return; }
  for (const v of views) {
    const P = (q) => { const [a, b] = v.p(q); return [v.at[0] + a * scale, v.at[1] - b * scale]; };
    g.strokeStyle = "#333"; g.lineWidth = 6; g.lineCap = "round";
    g.beginPath();
    last.arm.forEach((q, i) => { const [x, y] = P(q); if (i) g.lineTo(x, y); else g.moveTo(x, y); });
    g.stroke();
    g.fillStyle = "#333";
    for (const q of last.arm) { const [x, y] = P(q); g.beginPath(); g.arc(x, y, 4, 0, 7); g.fill(); }
    // The hand's recent path, and the target.
    g.strokeStyle = "#4a7bd0"; g.lineWidth = 1;
    g.beginPath();
    let pen = false;
    for (const t of ticks) {
      if (!t.arm) { pen = false; continue; }
      const [x, y] = P(t.arm[2]);
      if (pen) g.lineTo(x, y); else g.moveTo(x, y);
      pen = true;
    }
    g.stroke();
    if (last.target) {
      const [x, y] = P(last.target);
      g.strokeStyle = "#e07020"; g.lineWidth = 2;
      g.beginPath(); g.arc(x, y, 6, 0, 7); g.stroke();
    }
  }
}

function frame() {
  drawArea();
  drawTrace();
  drawArm();
  requestAnimationFrame(frame);
}
connect();
requestAnimationFrame(frame);
