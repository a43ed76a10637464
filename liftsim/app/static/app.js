// liftsim workbench: the design form, the side view, solves and their results.
// Plain JavaScript, no library: everything it needs ships with liftsim.
"use strict";

const $ = (id) => document.getElementById(id);
const form = $("form");
const state = {
  job: null,         // the solve job being followed
  current: null,     // the last job answer that succeeded (a lift)
  pinned: null,      // the pinned answer
  scenario: null,    // the resolved scenario of the form (for the side view)
  timer: null,
  popTimer: null,
};

// ---------------------------------------------------------------- the form
function val(name) { return form.elements[name].value.trim(); }
function checked(name) { return form.elements[name].checked; }
function num(text) { return text === "" ? text : (isNaN(Number(text)) ? text : Number(text)); }

function design() {
  return {
    name: val("name"),
    worker: { sex: val("sex"), by: form.querySelector("input[name=by]:checked").value,
              percentile: num(val("percentile")), height: num(val("height")),
              mass: num(val("mass")) },
    load: num(val("load")), box_width: num(val("box_width")),
    box_height: num(val("box_height")), duration: num(val("duration")),
    intervals: num(val("intervals")),
    table: { present: checked("table"), top_height: num(val("top_height")),
             front_edge_x: num(val("front_edge_x")), open_below: checked("open_below") },
    start: { x: num(val("start_x")), z: num(val("start_z")) },
    end: { on_table: checked("on_table"), inset: num(val("inset")),
           x: num(val("end_x")), z: num(val("end_z")) },
    base: state.base || {},
  };
}

function fill(d) {
  const set = (name, v) => { form.elements[name].value = v; };
  set("name", d.name); set("sex", d.worker.sex);
  form.querySelector(`input[name=by][value=${d.worker.by}]`).checked = true;
  set("percentile", d.worker.percentile); set("height", d.worker.height);
  set("mass", d.worker.mass);
  for (const k of ["load", "box_width", "box_height", "duration", "intervals"]) set(k, d[k]);
  form.elements.table.checked = d.table.present;
  set("top_height", d.table.top_height); set("front_edge_x", d.table.front_edge_x);
  form.elements.open_below.checked = d.table.open_below;
  set("start_x", d.start.x); set("start_z", d.start.z);
  form.elements.on_table.checked = d.end.on_table;
  set("inset", d.end.inset); set("end_x", d.end.x); set("end_z", d.end.z);
  state.base = d.base || {};
  syncWorker();
}

function syncWorker() {
  const byPercentile = form.querySelector("input[name=by]:checked").value === "percentile";
  form.elements.percentile.disabled = !byPercentile;
  form.elements.height.disabled = byPercentile;
  form.elements.mass.disabled = byPercentile;
  if (byPercentile) workerValues();
  const onTable = checked("on_table");
  form.elements.inset.disabled = !onTable;
  form.elements.end_x.disabled = onTable;
  form.elements.end_z.disabled = onTable;
}

// A worker by percentile: show the stature and mass it stands for.
async function workerValues() {
  const q = new URLSearchParams({ sex: val("sex"), percentile: val("percentile") });
  const answer = await (await fetch(`/api/worker?${q}`)).json();
  if (answer.ok) { form.elements.height.value = answer.height; form.elements.mass.value = answer.mass; }
}

// Errors are shown at their field, in the command line's words.
function clearErrors() {
  for (const el of form.querySelectorAll(".err")) el.textContent = "";
  for (const el of form.querySelectorAll(".bad")) el.classList.remove("bad");
}

function showError(field, message) {
  clearErrors();
  let best = null;
  for (const el of form.querySelectorAll(".err")) {
    const f = el.dataset.for;
    if ((field === f || field.startsWith(f + ".")) && (!best || f.length > best.dataset.for.length)) best = el;
  }
  (best || form.querySelector(".err[data-for=scenario]")).textContent = message;
  for (const el of form.querySelectorAll("[data-field]")) {
    const f = el.dataset.field;
    if (f === field || f.startsWith(field + ".") || field.startsWith(f + ".")) el.classList.add("bad");
  }
  status(message, "error");
}

function status(text, kind) {
  const el = $("status");
  el.textContent = text;
  el.className = kind || "";
}

// ---------------------------------------------------------------- the side view
const VIEW = { x0: -0.45, x1: 1.65, z0: -0.12, z1: 1.98, size: 420 };
const px = (x) => (x - VIEW.x0) / (VIEW.x1 - VIEW.x0) * VIEW.size;
const pz = (z) => VIEW.size - (z - VIEW.z0) / (VIEW.z1 - VIEW.z0) * VIEW.size;
const mx = (p) => VIEW.x0 + p / VIEW.size * (VIEW.x1 - VIEW.x0);
const mz = (p) => VIEW.z0 + (VIEW.size - p) / VIEW.size * (VIEW.z1 - VIEW.z0);
const SVG = "http://www.w3.org/2000/svg";

function el(tag, attrs, parent) {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  (parent || $("side")).appendChild(node);
  return node;
}

function rect(x0, z0, x1, z1, attrs) {
  return el("rect", { x: px(Math.min(x0, x1)), y: pz(Math.max(z0, z1)),
    width: Math.abs(px(x1) - px(x0)), height: Math.abs(pz(z0) - pz(z1)), ...attrs });
}

const BONES = [["heel", "toe"], ["heel", "ankle"], ["ankle", "toe"], ["ankle", "knee"],
  ["knee", "hip"], ["hip", "shoulder"], ["shoulder", "elbow"], ["elbow", "wrist"],
  ["wrist", "grip"]];

function figure(points, cls) {
  for (const [a, b] of BONES) {
    el("line", { x1: px(points[a][0]), y1: pz(points[a][1]), x2: px(points[b][0]),
      y2: pz(points[b][1]), class: cls });
  }
  el("circle", { cx: px(points.head[0]), cy: pz(points.head[1]), r: 9, class: cls });
}

function draw() {
  const svg = $("side");
  svg.replaceChildren();
  const d = design();
  el("line", { x1: 0, y1: pz(0), x2: VIEW.size, y2: pz(0), class: "floor" });
  for (let x = 0; x <= 1.5; x += 0.5) {
    el("text", { x: px(x) + 2, y: pz(0) + 14, class: "tick" }).textContent = `${x} m`;
  }
  const side = state.current && state.current.side;
  if (side) {
    figure(side.end, "stick ghost");
    figure(side.start, "stick");
    el("polyline", { points: side.box_path.map((p) => `${px(p[0])},${pz(p[1])}`).join(" "),
      class: "path" });
  }
  const t = d.table;
  if (t.present && isFinite(t.top_height) && isFinite(t.front_edge_x)) {
    const thick = 0.04;
    if (t.open_below) {
      rect(t.front_edge_x, t.top_height - thick, VIEW.x1, t.top_height, { class: "table" });
      rect(t.front_edge_x + 0.03, 0, t.front_edge_x + 0.06, t.top_height - thick, { class: "leg" });
    } else {
      rect(t.front_edge_x, 0, VIEW.x1, t.top_height, { class: "table" });
    }
    const top = el("line", { x1: px(t.front_edge_x), y1: pz(t.top_height), x2: VIEW.size,
      y2: pz(t.top_height), class: "handle h-top", "data-drag": "top" });
    top.appendChild(document.createElementNS(SVG, "title")).textContent = "drag: table height";
    const edge = el("line", { x1: px(t.front_edge_x), y1: pz(t.top_height) - 6,
      x2: px(t.front_edge_x), y2: pz(t.top_height) + 40, class: "handle h-edge", "data-drag": "edge" });
    edge.appendChild(document.createElementNS(SVG, "title")).textContent = "drag: table front edge";
    el("text", { x: px(t.front_edge_x) + 4, y: pz(t.top_height) - 6, class: "tick" })
      .textContent = `${Number(t.top_height).toFixed(2)} m`;
  }
  const w = Number(d.box_width), h = Number(d.box_height);
  const end = state.scenario && state.scenario.task.end.box_center;
  if (end && isFinite(w) && isFinite(h)) {
    rect(end[0] - w / 2, end[1] - h / 2, end[0] + w / 2, end[1] + h / 2, { class: "box end" });
  }
  if (isFinite(w) && isFinite(h) && isFinite(d.start.x) && isFinite(d.start.z)) {
    const box = rect(d.start.x - w / 2, d.start.z - h / 2, d.start.x + w / 2, d.start.z + h / 2,
      { class: "box handle", "data-drag": "box" });
    box.appendChild(document.createElementNS(SVG, "title")).textContent = "drag: where the box starts";
  }
}

function dragging() {
  const svg = $("side");
  let mode = null;
  const point = (ev) => {
    const r = svg.getBoundingClientRect();
    return [mx((ev.clientX - r.left) / r.width * VIEW.size), mz((ev.clientY - r.top) / r.height * VIEW.size)];
  };
  svg.addEventListener("pointerdown", (ev) => {
    mode = ev.target.dataset && ev.target.dataset.drag;
    if (mode) { svg.setPointerCapture(ev.pointerId); ev.preventDefault(); }
  });
  svg.addEventListener("pointermove", (ev) => {
    if (!mode) return;
    const [x, z] = point(ev);
    const r2 = (v) => String(Math.round(v * 100) / 100);
    if (mode === "top") form.elements.top_height.value = r2(z);
    if (mode === "edge") form.elements.front_edge_x.value = r2(x);
    if (mode === "box") { form.elements.start_x.value = r2(x); form.elements.start_z.value = r2(z); }
    draw();
  });
  svg.addEventListener("pointerup", () => { if (mode) { mode = null; changed(); } });
}

// ---------------------------------------------------------------- solving
async function post(url, body) {
  const r = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body) });
  return r.json();
}

async function check() {
  const answer = await post("/api/check", design());
  if (answer.ok) { clearErrors(); state.scenario = answer.scenario; }
  else showError(answer.field, answer.message);
  draw();
  return answer;
}

function changed() {
  syncWorker();
  draw();
  clearTimeout(state.timer);
  // A field that fires twice (Enter, then leaving it) must not restart the same solve.
  if (JSON.stringify(design()) === state.submitted) return;
  state.timer = setTimeout(() => solve(true), 350);
}

async function solve(warm) {
  clearTimeout(state.timer);
  state.submitted = JSON.stringify(design());
  const answer = await post("/api/solve", { design: design(), warm });
  if (!answer.ok) {
    document.body.dataset.state = "input-error";
    $("lift").classList.add("stale");
    showError(answer.field, answer.message); draw(); return;
  }
  clearErrors();
  state.scenario = answer.scenario;
  state.job = answer.job;
  document.body.dataset.job = answer.job;
  document.body.dataset.state = "running";
  draw();
  $("lift").classList.add("stale");
  $("bar").className = "busy";
  status(warm && answer.warm_from ? `solving warm from lift #${answer.warm_from}` :
    "solving from the atlas of solved lifts");
  follow(answer.job);
}

async function follow(id) {
  while (state.job === id) {
    const r = await fetch(`/api/job/${id}`);
    const job = await r.json();
    if (state.job !== id) return;  // a newer change took over
    if (job.state === "running" || job.state === "cancelled") {
      const line = job.lines.length ? job.lines[job.lines.length - 1] : "starting";
      status(`solving (${job.elapsed_s.toFixed(1)} s): ${line}`, "busy");
      await new Promise((ok) => setTimeout(ok, 200));
      continue;
    }
    finished(job);
    return;
  }
}

function finished(job) {
  document.body.dataset.state = job.state === "done" && job.success ? "lift" : "no-lift";
  $("bar").className = "";
  if (job.state !== "input_error") $("lift").classList.remove("stale");
  if (job.state === "input_error") {
    // The last lift stays, dimmed and marked as an earlier design's, until this one solves.
    document.body.dataset.state = "input-error";
    $("lift").classList.add("stale");
    showError(job.field, job.message);
    return;
  }
  if (job.state === "done" && job.success) {
    state.current = job;
    $("blocked").hidden = true;
    $("lift").hidden = false;
    $("playback").src = `/api/result/${job.result}/playback.html`;
    $("single").hidden = true;
    verdictPanel(job);
    constraintsPanel(job);
    downloads(job);
    comparePanel();
    $("pin").disabled = false;
    $("both").disabled = !state.pinned;
    const from = job.warm_start && job.warm_start.from === "solution" && job.warm_start.used
      ? "warm from the previous lift" : "from the atlas of solved lifts";
    status(`lift #${job.result} solved in ${job.elapsed_s.toFixed(1)} s (${from}); ` +
      `effort ${job.effort.toFixed(3)}`, "ok");
    draw();
    return;
  }
  // No lift for this design: never show the previous one as if it were its answer.
  state.current = null;
  $("lift").hidden = true;
  $("playback").removeAttribute("src");
  $("pin").disabled = true;
  $("both").disabled = true;
  $("downloads-body").textContent = "after a solve";
  const b = job.blocked;
  const box = $("blocked");
  box.hidden = false;
  box.replaceChildren();
  const h = document.createElement("h2");
  h.textContent = job.state === "infeasible" || (b.rule && job.state === "done")
    ? "No lift: the task is infeasible" : "No lift: the solver failed";
  box.append(h);
  for (const [label, text] of [["blocking rule", b.rule ? `${b.rule} (${b.meaning})` : "not found"],
    ["what to change", b.advice], ["message", b.message]]) {
    const p = document.createElement("p");
    p.innerHTML = `<b>${label}:</b> `;
    p.append(text);
    box.append(p);
  }
  box.querySelector("p").id = "blocking-rule";
  status(b.message, "error");
  draw();
}

// ---------------------------------------------------------------- results
const fmt = (v, digits, unit) => (v === null || v === undefined ? "n/a" :
  `${Number(v).toFixed(digits)}${unit ? " " + unit : ""}`);

function cell(tr, text, attrs) {
  const td = document.createElement("td");
  td.textContent = text;
  for (const [k, v] of Object.entries(attrs || {})) td.setAttribute(k, v);
  tr.append(td);
  return td;
}

function measures(v) {
  // [id, label, value, text, limit text]
  const rows = [
    ["li", "NIOSH lifting index", v.niosh.lifting_index, fmt(v.niosh.lifting_index, 2), "1"],
    ["rwl", "NIOSH RWL", v.niosh.rwl_kg, fmt(v.niosh.rwl_kg, 1, "kg"), ""],
    ["l5s1", "L5/S1 peak compression", v.l5s1.peak_compression_N,
      fmt(v.l5s1.peak_compression_N, 0, "N"), `${v.l5s1.action_limit_N} N`],
    ["shear", "L5/S1 peak |shear|", v.l5s1.peak_shear_N, fmt(v.l5s1.peak_shear_N, 0, "N"),
      `${v.l5s1.shear_limit_N} N`],
  ];
  for (const sex of ["female", "male"]) {
    rows.push([`capable-${sex}`, `${sex === "female" ? "women" : "men"} capable, whole lift`,
      v.capable.whole_lift[sex], fmt(v.capable.whole_lift[sex], 0, "%"),
      `${v.capable.target[sex]} %`]);
    for (const [joint, pct] of Object.entries(v.capable.per_joint[sex])) {
      rows.push([`capable-${sex}-${joint}`, `\u2003${joint}`, pct, fmt(pct, 0, "%"), ""]);
    }
  }
  return rows;
}

function verdictPanel(job) {
  const v = job.verdict;
  const body = $("verdict-body");
  body.replaceChildren();
  // The lift's one answer first, in the report's words (liftsim.Verdict).
  const answer = document.createElement("p");
  answer.id = "v-level";
  answer.className = `level ${v.verdict.level}`;
  // The reason starts with the level ("redesign: the L5/S1 ..."): bold it, once.
  const level = v.verdict.level, reason = v.verdict.reason;
  answer.innerHTML = `<b>${level}</b>`;
  answer.append(reason.startsWith(level + ":") ? reason.slice(level.length) : `: ${reason}`);
  if (v.verdict.disagreement) answer.append(" " + v.verdict.disagreement);
  body.append(answer);
  const table = document.createElement("table");
  for (const [id, label, value, text, limit] of measures(v)) {
    const tr = table.insertRow();
    cell(tr, label);
    cell(tr, text, { id: `v-${id}`, "data-value": value === null ? "" : String(value),
      class: "num" });
    cell(tr, limit ? `limit ${limit}` : "", { class: "small" });
  }
  body.append(table);
  const lim = document.createElement("p");
  lim.id = "v-limiting";
  // The verdict's limiting measure (worst first), the same as the report's.
  lim.innerHTML = "<b>limiting measure:</b> ";
  const worst = (v.verdict.measures || [])[0];
  lim.append(worst ? `${worst.label}: ${worst.level}` : "none (no valid lift)");
  body.append(lim);
  const peaks = document.createElement("p");
  peaks.className = "small";
  peaks.textContent = "peak |moment|/strength: " + Object.entries(v.peak_ratio)
    .map(([j, r]) => `${j} ${r.toFixed(2)}`).join(", ");
  body.append(peaks);
}

function constraintsPanel(job) {
  const body = $("constraints-body");
  body.replaceChildren();
  if (!job.constraints.length) { body.textContent = "no rule is active: only effort shapes it"; return; }
  const table = document.createElement("table");
  for (const g of job.constraints) {
    const tr = table.insertRow();
    cell(tr, g.meaning, { title: g.name });
    cell(tr, `${g.active} active`, { class: "small" });
    cell(tr, `${g.per_unit.toPrecision(3)} s per ${g.unit}`, { class: "small" });
  }
  body.append(table);
}

function downloads(job) {
  const body = $("downloads-body");
  body.replaceChildren();
  for (const [file, label] of [["report.html", "report (HTML)"], ["report.pdf", "report (PDF)"],
    ["solution.json", "solution.json"], ["opensim.zip", "OpenSim files (.osim, .mot, .sto, .trc)"],
    ["scenario.toml", "scenario TOML"]]) {
    const a = document.createElement("a");
    a.href = `/api/result/${job.result}/${file}`;
    a.textContent = label;
    a.setAttribute("download", "");
    a.id = `dl-${file.replace(".", "-")}`;
    body.append(a, document.createElement("br"));
  }
}

function comparePanel() {
  const body = $("compare-body");
  const a = state.pinned, b = state.current;
  if (!a || !b) return;
  body.replaceChildren();
  const table = document.createElement("table");
  const head = table.insertRow();
  for (const t of ["", `pinned #${a.result}`, `current #${b.result}`, "difference"]) cell(head, t);
  const rowsA = measures(a.verdict), rowsB = measures(b.verdict);
  rowsA.forEach((ra, k) => {
    const rb = rowsB[k];
    const tr = table.insertRow();
    cell(tr, ra[1]);
    cell(tr, ra[3], { class: "num" });
    cell(tr, rb[3], { class: "num" });
    const digits = ra[0] === "li" ? 2 : (ra[0] === "rwl" ? 1 : 0);
    let diff = "n/a";
    if (ra[2] !== null && rb[2] !== null) {
      const d = Number((rb[2] - ra[2]).toFixed(digits));  // as the shown figures differ
      diff = d === 0 ? "same" : (d > 0 ? "+" : "") + d.toFixed(digits);
    }
    cell(tr, diff, { class: "num", id: `d-${ra[0]}` });
  });
  const tr = table.insertRow();
  const level = table.insertRow();
  cell(level, "verdict");
  cell(level, a.verdict.verdict.level);
  cell(level, b.verdict.verdict.level, { id: "d-level" });
  cell(level, a.verdict.verdict.level === b.verdict.verdict.level ? "same" : "changed");
  cell(tr, "limiting measure");
  cell(tr, a.verdict.verdict.limiting);
  cell(tr, b.verdict.verdict.limiting);
  body.append(table);
}

// ---------------------------------------------------------------- population
async function population() {
  const answer = await post("/api/population", design());
  if (!answer.ok) { showError(answer.field, answer.message); return; }
  clearInterval(state.popTimer);
  state.popTimer = setInterval(populationPoll, 1000);
  populationPoll();
}

async function populationPoll() {
  const r = await (await fetch("/api/population")).json();
  if (r.job === null) return;
  $("population-bar").firstElementChild.style.width = `${100 * r.done / r.total}%`;
  const body = $("population-body");
  body.replaceChildren();
  const p = document.createElement("p");
  p.id = "population-progress";
  p.textContent = `${r.done} of ${r.total} lifts solved${r.running ? ", running" : ""}`;
  body.append(p);
  const table = document.createElement("table");
  const percentiles = [...new Set(r.rows.map((x) => x.percentile))];
  const head = table.insertRow();
  cell(head, "percent capable");
  for (const q of percentiles) cell(head, `${q}th`);
  for (const sex of ["female", "male"]) {
    const tr = table.insertRow();
    cell(tr, sex === "female" ? "women" : "men");
    for (const row of r.rows.filter((x) => x.sex === sex)) {
      const text = row.status === "success" ? fmt(row.capable, 0, "%") : row.status;
      cell(tr, text, { class: "num", title: `${row.height} m, ${row.mass} kg` +
        (row.message ? `: ${row.message}` : "") + (row.l5s1 ? `; L5/S1 ${row.l5s1.toFixed(0)} N` : ""),
        id: `pop-${sex}-${row.percentile}` });
    }
  }
  body.append(table);
  if (!r.running) clearInterval(state.popTimer);
}

// ---------------------------------------------------------------- start
async function loadFile(file) {
  const text = await file.text();
  const r = await fetch("/api/load", { method: "POST", headers: { "Content-Type": "application/toml" }, body: text });
  const answer = await r.json();
  if (!answer.ok) { showError(answer.field, answer.message); return; }
  fill(answer.design);
  status(`loaded ${file.name}` + (answer.design.note ? `: ${answer.design.note}` : ""));
  solve(true);
}

function start() {
  form.addEventListener("change", (ev) => {
    if (ev.target.id === "load-file") return;
    if (ev.target.name === "sex" || ev.target.name === "percentile" || ev.target.name === "by") {
      syncWorker();
    }
    changed();
  });
  form.addEventListener("input", () => { draw(); });
  $("fresh").addEventListener("click", () => solve(false));
  $("load-file").addEventListener("change", (ev) => { if (ev.target.files[0]) loadFile(ev.target.files[0]); });
  $("pin").addEventListener("click", () => {
    state.pinned = state.current;
    $("both").disabled = false;
    $("compare-body").textContent = `pinned lift #${state.pinned.result}; change the design to compare`;
  });
  $("both").addEventListener("click", () => {
    if (!state.pinned || !state.current) return;
    $("playback").src = `/api/compare/${state.pinned.result}/${state.current.result}/playback.html`;
    $("single").hidden = false;
  });
  $("single").addEventListener("click", () => {
    $("playback").src = `/api/result/${state.current.result}/playback.html`;
    $("single").hidden = true;
  });
  $("population-run").addEventListener("click", population);
  dragging();
  syncWorker();
  check().then((answer) => { if (answer.ok) solve(false); });
}

start();
