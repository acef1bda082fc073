// regard console: one WebSocket in, plots and a scene drawn on canvases, commands out.
// No framework and no build step; nothing is fetched from outside this server.
"use strict";

const WINDOW_S = 120;                 // seconds of history shown in the plots
const BANDS = { low: [0, 33.5], medium: [33.5, 66.5], high: [66.5, 100] };
const COLORS = ["#4c8bf5", "#f2a53a", "#3aa76d", "#d93025", "#8e5bd8", "#1aa3b8", "#c2185b", "#6d4c41"];
const token = new URLSearchParams(location.search).get("token");
const state = { updates: 0, info: {}, personId: "p0", last: null, events: new Set(), socket: null };
window.regardConsole = state;           // for tests and the curious

const $ = (id) => document.getElementById(id);
const fmt = (v, digits = 2) => (v === null || v === undefined ? "–" :
  typeof v === "number" ? v.toFixed(digits) : String(v));

// ------------------------------------------------------------------ plots

class LinePlot {
  constructor(canvas, { min = 0, max = 1, series = [], band = null, dots = false }) {
    this.canvas = canvas; this.ctx = canvas.getContext("2d");
    this.min = min; this.max = max; this.series = series; this.band = band; this.dots = dots;
    this.data = new Map(series.map((s) => [s.key, []]));
    this.points = 0;
  }
  push(t, key, value) {
    if (value === null || value === undefined || !Number.isFinite(value)) return;
    if (!this.data.has(key)) {
      this.data.set(key, []);
      this.series.push({ key, label: key, color: COLORS[this.series.length % COLORS.length] });
    }
    const points = this.data.get(key);
    points.push([t, value]);
    while (points.length && points[0][0] < t - WINDOW_S) points.shift();
    this.points += 1;
    this.canvas.dataset.points = String(this.points);
  }
  draw(now, bandGoal) {
    const { ctx, canvas } = this; const w = canvas.width, h = canvas.height, pad = 26;
    ctx.clearRect(0, 0, w, h);
    const span = Math.min(WINDOW_S, Math.max(30, now));        // grows to the window
    const start = Math.max(0, now - span);
    const x = (t) => pad + ((t - start) / span) * (w - pad - 8);
    const y = (v) => h - 14 - ((v - this.min) / (this.max - this.min)) * (h - 22);
    if (this.band && bandGoal && BANDS[bandGoal]) {
      const [lo, hi] = BANDS[bandGoal];
      ctx.fillStyle = "rgba(255, 209, 102, 0.35)";
      ctx.fillRect(pad, y(hi), w - pad - 8, y(lo) - y(hi));
    }
    ctx.strokeStyle = "#e3e6ea"; ctx.fillStyle = "#6b7380"; ctx.font = "10px system-ui"; ctx.lineWidth = 1;
    for (const v of [this.min, (this.min + this.max) / 2, this.max]) {
      ctx.beginPath(); ctx.moveTo(pad, y(v)); ctx.lineTo(w - 8, y(v)); ctx.stroke();
      ctx.fillText(String(Math.round(v * 100) / 100), 2, y(v) + 3);
    }
    ctx.fillText(`${start.toFixed(0)} s`, pad, h - 2);
    ctx.fillText(`${(start + span).toFixed(0)} s`, w - 40, h - 2);
    let legend = pad + 4;
    for (const s of this.series) {
      const points = this.data.get(s.key) || [];
      ctx.strokeStyle = s.color; ctx.fillStyle = s.color; ctx.lineWidth = 1.6;
      if (this.dots) {
        for (const [t, v] of points) { ctx.beginPath(); ctx.arc(x(t), y(v), 2.5, 0, 2 * Math.PI); ctx.fill(); }
      } else {
        ctx.beginPath();
        points.forEach(([t, v], i) => (i ? ctx.lineTo(x(t), y(v)) : ctx.moveTo(x(t), y(v))));
        ctx.stroke();
      }
      ctx.fillText(s.label, legend, 10); legend += ctx.measureText(s.label).width + 14;
    }
  }
}

const plots = {
  dgei: new LinePlot($("plot-dgei"), { min: 0, max: 100, band: true, series: [{ key: "score", label: "score", color: "#1d2430" }] }),
  components: new LinePlot($("plot-components"), { min: 0, max: 1, series: [
    { key: "ar", label: "attention ratio", color: COLORS[0] }, { key: "h_norm", label: "entropy", color: COLORS[1] },
    { key: "c", label: "consistency", color: COLORS[2] }, { key: "d", label: "sufficiency", color: COLORS[3] }] }),
  levels: new LinePlot($("plot-levels"), { min: 0, max: 10, series: [
    { key: "head", label: "head 0-2", color: COLORS[0] }, { key: "navigation", label: "navigation 0-4", color: COLORS[1] },
    { key: "gesture", label: "gesture 0-10", color: COLORS[2] }, { key: "volume", label: "volume 0-10", color: COLORS[3] }] }),
  actions: new LinePlot($("plot-actions"), { min: -100, max: 100, dots: true, series: [{ key: "reward", label: "reward", color: COLORS[4] }] }),
  engaged: new LinePlot($("plot-engaged"), { min: 0, max: 1, series: [] }),
};

function addPoints(topic, p) {
  if (!p) return;
  if (topic === "/dgei") {
    plots.dgei.push(p.t, "score", p.score);
    for (const k of ["ar", "h_norm", "c", "d"]) plots.components.push(p.t, k, p[k]);
  } else if (topic === "/levels") {
    for (const k of ["head", "navigation", "gesture", "volume"]) plots.levels.push(p.t, k, p[k]);
  } else if (topic === "/action") {
    plots.actions.push(p.t, "reward", p.reward);
  } else if (topic === "/engagement") {
    for (const [id, v] of Object.entries(p.p || {})) plots.engaged.push(p.t, id, v);
  }
}

// ------------------------------------------------------------------ scene and head

function roleValues(motor) {
  const roles = state.info.roles || {};
  const values = {};
  for (const [dof, value] of Object.entries(motor || {})) {
    const role = roles[dof];
    if (!role || value === null) continue;
    const [name, sign] = role;
    values[name] = values[name] === undefined ? sign * value : (values[name] + sign * value) / 2;
  }
  return values;
}

function drawScene(update) {
  const canvas = $("scene"), ctx = canvas.getContext("2d"), w = canvas.width, h = canvas.height;
  const far = Math.max(0, ...(update.people || []).map((p) => p.distance || 0));
  const range = Math.min(12, Math.max(6, Math.ceil(far + 0.5)));  // metres shown ahead
  const scale = (h - 30) / range, ox = w / 2, oy = h - 20;   // x forward is up, y left is left
  const px = (x, y) => [ox - y * scale, oy - x * scale];
  ctx.clearRect(0, 0, w, h);
  ctx.strokeStyle = "#e3e6ea"; ctx.fillStyle = "#6b7380"; ctx.font = "10px system-ui";
  for (let r = 1; r <= range; r++) {
    ctx.beginPath(); ctx.arc(ox, oy, r * scale, Math.PI, 2 * Math.PI); ctx.stroke();
    ctx.fillText(`${r} m`, ox + 3, oy - r * scale + 11);
  }
  const roles = roleValues(update.motor);
  const yaw = (roles.head_lr || 0) + (roles.eyes_lr || 0);
  ctx.strokeStyle = "#d93025"; ctx.lineWidth = 2; ctx.beginPath(); ctx.moveTo(ox, oy);
  const [gx, gy] = px(range * 0.92 * Math.cos(yaw), range * 0.92 * Math.sin(yaw)); ctx.lineTo(gx, gy); ctx.stroke();
  ctx.fillStyle = "#1d2430"; ctx.beginPath(); ctx.arc(ox, oy, 9, 0, 2 * Math.PI); ctx.fill();
  ctx.fillText("robot", ox + 12, oy + 4);
  for (const p of update.people || []) {
    if (p.x === null || p.y === null) continue;
    const [cx, cy] = px(p.x, p.y);
    const radius = 6 + 10 * Math.min(1, p.phi || 0);
    ctx.fillStyle = p.engaged ? "rgba(58,167,109,0.8)" : "rgba(76,139,245,0.7)";
    ctx.beginPath(); ctx.arc(cx, cy, radius, 0, 2 * Math.PI); ctx.fill();
    if (p.of_interest) { ctx.strokeStyle = "#d93025"; ctx.lineWidth = 3; ctx.beginPath(); ctx.arc(cx, cy, radius + 5, 0, 2 * Math.PI); ctx.stroke(); }
    ctx.fillStyle = "#1d2430";
    ctx.fillText(`${p.id} ${fmt(p.distance, 1)} m Φ ${fmt(p.phi)} Θ ${fmt(p.theta)}`, cx + radius + 3, cy + 3);
  }
}

function drawHead(motor) {
  const r = roleValues(motor), deg = 180 / Math.PI;
  const yaw = r.head_lr || 0, pitch = r.head_ud || 0, tilt = r.head_tilt || 0;
  $("head-group").setAttribute("transform",
    `translate(${(-yaw * 70).toFixed(1)},${(-pitch * 70).toFixed(1)}) rotate(${(-tilt * deg).toFixed(1)}) scale(${Math.cos(yaw).toFixed(3)},1)`);
  const ex = -(r.eyes_lr || 0) * 28, ey = -(r.eyes_ud || 0) * 28;
  for (const side of ["left", "right"]) $(`pupil-${side}`).setAttribute("transform", `translate(${ex.toFixed(1)},${ey.toFixed(1)})`);
  const lidOf = (side) => {
    const dof = Object.entries(state.info.roles || {}).find(([n, [role]]) => role === "lids" && n.includes(side));
    return dof ? motor[dof[0]] : r.lids;
  };
  for (const side of ["left", "right"]) {
    const closed = Math.max(0, Math.min(1, lidOf(side) || 0));
    $(`lid-${side}`).setAttribute("height", (32 * closed).toFixed(1));
  }
  const browOf = (side) => {
    const dof = Object.entries(state.info.roles || {}).find(([n, [role]]) => role === "brows" && n.includes(side));
    return dof ? motor[dof[0]] : r.brows;
  };
  for (const side of ["left", "right"]) $(`brow-${side}`).setAttribute("transform", `translate(0,${(-(browOf(side) || 0) * 8).toFixed(1)})`);
  $("motor").innerHTML = Object.entries(motor || {}).map(([k, v]) =>
    `<tr><td>${k}</td><td>${fmt(v, 3)}</td></tr>`).join("");
}

// ------------------------------------------------------------------ tables and facts

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" }[c]));
}

function drawPeople(people) {
  $("people").querySelector("tbody").innerHTML = (people || []).map((p) =>
    `<tr class="${p.of_interest ? "interest" : ""}" data-person="${escapeHtml(p.id)}"><td>${escapeHtml(p.id)}</td><td>${fmt(p.distance, 1)}</td>` +
    `<td>${fmt(p.phi)}</td><td>${fmt(p.theta)}</td><td>${fmt(p.p_engaged)}</td><td>${escapeHtml(p.intention || "–")}</td>` +
    `<td>${escapeHtml(p.comfort || "–")}</td><td>${fmt(p.comfort_index)}</td><td>${fmt(p.naturalness)}</td></tr>`).join("");
}

function drawFacts(update) {
  const f = update.facts || {};
  const rows = [["session time", `${fmt(f.t, 1)} s` + (f.duration_s ? ` of ${fmt(f.duration_s, 0)} s` : "")],
    ["wall time", `${fmt(f.wall_s, 1)} s`],
    ["goal phase", f.phase ? `${f.phase.goal} (${f.phase.set_by})` + (f.phase.next_change_s !== null ? `, next change at ${fmt(f.phase.next_change_s, 0)} s` : "") : "–"],
    ["stage rates", Object.entries(f.rates_hz || {}).map(([k, v]) => `${k} ${v.toFixed(0)} Hz`).join(", ") || "–"],
    ["dropped samples", fmt(f.dropped, 0)], ["deadline misses", fmt(f.deadline_misses, 0)],
    ["failures", Object.entries(f.failures || {}).map(([k, v]) => `${k}: ${v}`).join(", ") || "none"],
    ["source stalled", f.stalled ? "yes" : "no"]];
  if (f.recorded) rows.push(["recording", f.recording], ["finished", f.finished ? "yes" : "no"]);
  $("facts").innerHTML = rows.map(([k, v]) => `<dt>${k}</dt><dd>${escapeHtml(v)}</dd>`).join("");
}

function describe(event) {
  const d = event.data || {};
  switch (event.topic) {
    case "/runtime/health": return [`${d.kind} ${d.stage}${d.message ? ": " + d.message : ""}`, d.kind !== "resume"];
    case "/runtime/control": return [`operator: ${d.command}${d.detail ? " " + d.detail : ""}`, false];
    case "/events/mark": return [`mark: ${d.note}`, false];
    case "/dialogue": return [`robot to ${d.person_id}: “${d.text}”`, false];
    case "/goal": return [`goal ${d.goal} (${d.source})`, false];
    default: return [event.topic, false];
  }
}

function addEvents(events) {
  const list = $("events");
  for (const e of events || []) {
    if (state.events.has(e.seq)) continue;
    state.events.add(e.seq);
    const [text, warning] = describe(e);
    const li = document.createElement("li");
    li.textContent = `${e.t.toFixed(1)} s  ${text}`;
    li.dataset.topic = e.topic;
    if (warning) li.className = "warning";
    list.prepend(li);
    while (list.children.length > 200) list.lastChild.remove();
  }
}

// ------------------------------------------------------------------ updates

function onUpdate(u) {
  state.updates += 1; state.last = u;
  for (const [topic, p] of Object.entries(u.points || {})) addPoints(topic, p);
  const goal = u.goal ? u.goal.goal : (u.facts.phase ? u.facts.phase.goal : null);
  $("t").textContent = fmt(u.t, 1);
  $("goal").textContent = goal || "–";
  $("phase").textContent = u.facts.phase ? `${u.facts.phase.goal} (${u.facts.phase.set_by})` : (u.facts.recorded ? "recording" : "–");
  const sel = u.selection;
  $("state").textContent = sel ? sel.state : "–";
  $("selection").textContent = sel ? `selection: ${sel.state}` + (sel.person_of_interest ? ` · ${sel.person_of_interest} · Φ ${fmt(sel.phi)}` : "") +
    ` · ${fmt(sel.time_in_state_s, 1)} s in state` : "selection: –";
  $("layers").textContent = `layers: ${(u.layers || []).join(", ") || "–"}`;
  document.querySelectorAll("button.goal").forEach((b) => b.classList.toggle("active", b.dataset.goal === goal));
  const status = $("status");
  status.className = "pill" + (u.facts.robot_stopped ? " stopped" : u.facts.paused ? " paused" : "");
  status.textContent = u.facts.robot_stopped ? "robot stopped" : u.facts.paused ? "paused" : (u.facts.finished ? "finished" : "live");
  if (u.facts.remote && !u.facts.remote.connected) { status.className = "pill stopped"; status.textContent = "session lost"; }
  $("pause").textContent = u.facts.paused ? "Resume" : "Pause";
  const rs = $("robot-stop");
  rs.textContent = u.facts.robot_stopped ? "Release robot" : "ROBOT STOP";
  rs.classList.toggle("released", !!u.facts.robot_stopped);
  const now = u.t || 0;
  for (const [name, plot] of Object.entries(plots)) plot.draw(now, name === "dgei" ? goal : null);
  drawScene(u); drawHead(u.motor || {}); drawPeople(u.people); drawFacts(u); addEvents(u.events);
  const card = $("camera-card");
  if (u.camera) {
    card.hidden = false;
    if (state.updates % 2 === 0) $("camera").src = `/api/frame.jpg?ts=${Date.now()}` + (token ? `&token=${encodeURIComponent(token)}` : "");
  } else card.hidden = true;
}

function onHistory(h) {
  state.info = h.info || {}; state.personId = h.person_id || "p0";
  $("person").textContent = state.personId;
  for (const [topic, points] of Object.entries(h.series || {})) for (const p of points) addPoints(topic, p);
  addEvents(h.events);
  document.title = `regard console · ${state.info.source || "session"}`;
}

function send(command) {
  if (!state.socket || state.socket.readyState !== WebSocket.OPEN) { say("not connected", true); return; }
  state.socket.send(JSON.stringify(command));
}

function say(text, error = false) {
  const m = $("message"); m.textContent = text; m.style.color = error ? "#ffd9d6" : "#d6f5e3";
}

function connect(delay = 500) {
  const url = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws` + (token ? `?token=${encodeURIComponent(token)}` : "");
  const socket = new WebSocket(url);
  state.socket = socket;
  socket.onopen = () => { $("status").className = "pill"; $("status").textContent = "live"; delay = 500; };
  socket.onmessage = (event) => {
    const message = JSON.parse(event.data);
    if (message.type === "update") onUpdate(message);
    else if (message.type === "history") onHistory(message);
    else if (message.type === "ack") say(`done: ${message.command}`);
    else if (message.type === "error") say(message.error, true);
  };
  socket.onclose = (event) => {
    $("status").className = "pill off";
    $("status").textContent = event.code === 4401 ? "refused: token" : "disconnected";
    if (event.code !== 4401) setTimeout(() => connect(Math.min(delay * 2, 5000)), delay);
  };
}

document.querySelectorAll("button.goal").forEach((b) => b.addEventListener("click", () => send({ command: "goal", goal: b.dataset.goal })));
$("pause").addEventListener("click", () => send({ command: state.last && state.last.facts.paused ? "resume" : "pause" }));
$("stop").addEventListener("click", () => { if (confirm("End the session? The robot rests and the recording is closed.")) send({ command: "stop" }); });
$("robot-stop").addEventListener("click", () => send({ command: state.last && state.last.facts.robot_stopped ? "robot_release" : "robot_stop" }));
$("mark-form").addEventListener("submit", (e) => { e.preventDefault(); send({ command: "mark", note: $("mark-note").value }); $("mark-note").value = ""; });
document.addEventListener("keydown", (e) => { if (e.key === "Escape") send({ command: "robot_stop" }); });  // panic key
connect();
