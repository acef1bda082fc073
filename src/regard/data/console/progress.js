// regard console: the panel of a guided procedure (live calibration, online training).
// It reads the `progress` entry of each update (window.regardConsole.last, kept by
// console.js) and draws the same prompts and progress the terminal prints.
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const fmt = (v, digits = 1) => (v === null || v === undefined ? "–" :
    typeof v === "number" ? v.toFixed(digits) : String(v));
  const pct = (v) => (v === null || v === undefined ? "–" : `${Math.round(100 * v)} %`);
  const esc = (text) => String(text).replace(/[&<>"']/g, (c) =>
    ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" }[c]));
  let shown = null;

  function layout(procedure) {
    if (procedure === shown) return;
    shown = procedure;
    $("progress-card").hidden = !procedure;
    // what a session shows and a procedure does not have
    for (const id of ["scene-card", "people-card", "head-card", "facts-card"]) $(id).hidden = !!procedure;
    $("plots-card").hidden = procedure === "calibration";
    // online training plots its score, levels and rewards; a live experiment its levels
    const plotted = procedure === "experiment" ? ["plot-levels"] :
      procedure ? ["plot-dgei", "plot-levels", "plot-actions"] : null;
    for (const id of ["plot-dgei", "plot-components", "plot-levels", "plot-actions", "plot-engaged"]) {
      const hide = plotted !== null && !plotted.includes(id);
      $(id).hidden = hide; $(id).previousElementSibling.hidden = hide;
    }
    document.querySelectorAll("button.goal").forEach((b) => { b.disabled = !!procedure; });
  }

  function calibration(c) {
    $("progress-title").textContent = c.mode === "check" ? "Calibration check" : "Calibration";
    const prompt = c.prompt;
    const result = c.result;
    $("cal-prompt").textContent = result ? (result.ok ? "Calibration done." : "Calibration refused.") :
      (prompt ? prompt.text : "Starting…");
    $("cal-visit").textContent = prompt ? `target ${prompt.visit} of ${prompt.visits}, round ${prompt.round} of ${prompt.rounds}` : "–";
    $("cal-phase").textContent = c.phase === "settle" ? "settling (not collected)" : c.phase === "fixation" ? "collecting" : "about to start";
    $("cal-countdown").textContent = fmt(c.remaining_s, 1);
    $("cal-visit").parentElement.hidden = !!result;
    const full = c.phase === "settle" ? c.settle_s : c.fixation_s;
    const left = c.remaining_s === null || c.remaining_s === undefined ? full : c.remaining_s;
    $("cal-bar").style.width = result ? "100%" : full ? `${(100 * (1 - left / full)).toFixed(1)}%` : "0%";
    const reports = new Map(((result && result.targets) || []).map((r) => [r.target, r]));
    $("cal-targets").querySelector("tbody").innerHTML = (c.rows || []).map((row) => {
      const r = reports.get(row.target);
      const seen = row.collected.map((k) => `${k.seen}/${k.frames}`).join(", ") || "–";
      const verdict = r ? (r.problem ? "fails" : "ok") : "–";
      const current = prompt && prompt.target === row.target && !result;
      return `<tr class="${current ? "current" : ""}" data-target="${esc(row.target)}"><td>${esc(row.target)}</td>` +
        `<td>${esc(seen)}</td><td>${fmt(r && r.accuracy_deg)}</td><td>${fmt(r && r.precision_deg)}</td>` +
        `<td>${r ? pct(r.share_correct) : "–"}</td><td class="${verdict === "fails" ? "fails" : ""}" title="${esc((r && r.problem) || "")}">${verdict}</td></tr>`;
    }).join("");
    const out = $("cal-result");
    out.className = "result" + (result ? (result.ok ? " ok" : " refused") : "");
    out.textContent = result ? (result.ok ? "accepted: every target passes" : result.refusal) : "";
  }

  function online(o, facts) {
    $("progress-title").textContent = "Online training";
    const s = o.step || {};
    const t = s.t_s !== undefined ? s.t_s : (o.t_s || 0);
    const limit = o.limit_s || s.limit_s || 0;
    $("online-bar").style.width = limit ? `${Math.min(100, (100 * t) / limit).toFixed(1)}%` : "0%";
    const checkpoints = o.checkpoints || [];
    const last = checkpoints.length ? checkpoints[checkpoints.length - 1] : null;
    const rows = [
      ["elapsed", `${fmt(t, 0)} s of ${fmt(limit, 0)} s`],
      ["steps", s.step !== undefined ? `${s.step} (${o.invalid || 0} invalid, not learned)` : "–"],
      ["goal", s.goal ? `${s.goal} (band ${fmt(s.band[0], 0)}-${fmt(s.band[1], 0)})` : "–"],
      ["score", s.score !== undefined ? `${fmt(s.score, 1)} ${s.in_band ? "in band" : "out of band"}` : "–"],
      ["levels", s.levels ? `head ${s.levels.head} · navigation ${s.levels.navigation} · gesture ${s.levels.gesture} · volume ${s.levels.volume}` : "–"],
      ["reward", s.reward !== undefined ? fmt(s.reward, 1) : "–"],
      ["checkpoints", last ? `${checkpoints.length}, last at step ${last.step}: ${last.path}` : "none yet"],
      ["state", facts.robot_stopped ? "robot stopped (held)" : facts.paused ? "paused" : o.end ? `ended: ${o.end.stopped_by}` : facts.stopping ? "stopping after this step" : "training"],
    ];
    $("online-facts").innerHTML = rows.map(([k, v]) => `<dt>${k}</dt><dd data-fact="${k}">${esc(v)}</dd>`).join("");
  }

  function experiment(e, facts) {
    $("progress-title").textContent = "Live experiment";
    const lines = e.lines || [];
    $("exp-line").textContent = lines.length ? lines[lines.length - 1] : "Starting…";
    $("exp-lines").innerHTML = lines.map((l) => `<li>${esc(l)}</li>`).join("");
    const s = e.step || {};
    const rows = [
      ["time", s.t_s !== undefined ? `${fmt(s.t_s, 0)} s` : "–"],
      ["steps", s.step !== undefined ? `${s.step} (${e.invalid || 0} could not be scored)` : "–"],
      ["last step", s.step !== undefined ? (s.valid ? `scored, ${s.frames} frames` : `not scored: ${s.reason}`) : "–"],
      ["levels", s.levels ? `head ${s.levels.head} · navigation ${s.levels.navigation} · gesture ${s.levels.gesture} · volume ${s.levels.volume}` : "–"],
      ["state", e.end ? `ended: ${e.end.folder}` : facts.robot_stopped ? "robot stopped (held)" : facts.paused ? "paused" : facts.stopping ? "stopping" : "running"],
    ];
    $("exp-facts").innerHTML = rows.map(([k, v]) => `<dt>${k}</dt><dd data-fact="${k}">${esc(v)}</dd>`).join("");
  }

  function render() {
    const u = window.regardConsole && window.regardConsole.last;
    const p = u && u.progress;
    layout(p ? p.procedure : null);
    if (!p || !p.procedure) return;
    $("calibration-panel").hidden = p.procedure !== "calibration";
    $("online-panel").hidden = p.procedure !== "online";
    $("experiment-panel").hidden = p.procedure !== "experiment";
    if (p.procedure === "calibration" && p.calibration) calibration(p.calibration);
    if (p.procedure === "online" && p.online) online(p.online, u.facts || {});
    if (p.procedure === "experiment" && p.experiment) experiment(p.experiment, u.facts || {});
  }

  setInterval(render, 100);
})();
