// The labelling page: join, then label each plan step by step, then score it.
// All text from the server is inserted with textContent / createTextNode, never as HTML.
"use strict";

const SVGNS = "http://www.w3.org/2000/svg";
const store = window.localStorage;
let me = null;        // {annotator, token, name}
let view = null;      // the view being shown (from the server)
let busy = false;

const $ = (id) => document.getElementById(id);

function el(tag, attrs = {}, text = null) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== null) e.textContent = text;
  return e;
}

function svg(tag, attrs = {}, text = null) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text !== null) e.textContent = text;
  return e;
}

function clear(node) { while (node.firstChild) node.removeChild(node.firstChild); }

function show(section) {
  for (const id of ["join", "step", "score", "done"]) $(id).hidden = id !== section;
}

function message(text, info = false) {
  const m = $("message");
  m.textContent = text || "";
  m.className = info ? "info" : "";
  m.hidden = !text;
}

// -- HTTP --------------------------------------------------------------------------------
async function api(method, path, body) {
  const headers = {"Accept": "application/json"};
  if (me) headers["Authorization"] = "Bearer " + me.token;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  const res = await fetch(path, {method, headers,
    body: body === undefined ? undefined : JSON.stringify(body)});
  let data = null;
  try { data = await res.json(); } catch (e) { data = null; }
  if (!res.ok) {
    const err = new Error((data && data.error) || ("HTTP " + res.status));
    err.status = res.status;
    throw err;
  }
  return data;
}

const base = () => "/api/annotators/" + me.annotator;

async function load(promise) {
  if (busy) return;
  busy = true;
  try {
    const data = await promise();
    message("");
    render(data && data.next ? data.next : data);
  } catch (e) {
    if (e.status === 401) { logout(); message("Please join again: " + e.message); }
    else message(e.message);
  } finally { busy = false; }
}

function logout() {
  me = null; store.removeItem("explicable.me"); show("join"); $("who").textContent = "";
}

// -- drawing -----------------------------------------------------------------------------
function drawState(container, state) {
  clear(container);
  if (!state) return;
  const d = state.drawing || {kind: "none"};
  if (d.kind === "rover") { container.appendChild(drawRover(d)); container.appendChild(roverLegend(d)); }
  else if (d.kind === "blocks") container.appendChild(drawBlocks(d));
  if (d.kind === "atoms" || (d.kind !== "rover" && d.kind !== "blocks")) {
    if (!state.atoms) { container.appendChild(el("p", {}, "(no state available)")); return; }
    const ul = el("ul", {"class": "atoms", "aria-label": "state atoms"});
    for (const a of state.atoms) ul.appendChild(el("li", {}, a));
    if (!state.atoms.length) ul.appendChild(el("li", {}, "(nothing holds)"));
    container.appendChild(ul);
  }
}

function drawRover(d) {
  const C = 64, P = 6, w = d.width, h = d.height;
  const s = svg("svg", {width: w * C + 2 * P, height: h * C + 2 * P, role: "img",
                        "aria-label": "rover grid"});
  const cx = (c) => P + c[0] * C, cy = (c) => P + c[1] * C;
  const key = (c) => c[0] + "," + c[1];
  const visited = new Set((d.visited || []).map(key));
  const diamond = (x, y, r, kind) => svg("path", {d: `M${x} ${y - r}L${x + r} ${y}L${x} ${y + r}L${x - r} ${y}Z`,
    fill: "#e89b0c", stroke: "#8a5a00", "data-kind": kind});
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
    s.appendChild(svg("rect", {x: P + x * C, y: P + y * C, width: C, height: C,
      fill: visited.has(x + "," + y) ? "#eef5ff" : "#ffffff", stroke: "#c7ced6"}));
    s.appendChild(svg("text", {x: P + x * C + 3, y: P + y * C + 11, "font-size": 9,
      fill: "#9aa4ad"}, "l" + (y * w + x)));
  }
  for (const o of d.observations || []) {
    s.appendChild(svg("circle", {cx: cx(o.cell) + C / 2, cy: cy(o.cell) + C / 2 + 3, r: C * 0.3,
      fill: o.done ? "#bfeec6" : "none", stroke: "#2e8b3e", "stroke-width": 2,
      "stroke-dasharray": o.done ? "" : "4 3", "data-kind": o.done ? "observed" : "to-observe"}));
  }
  for (const st of d.storages || []) {
    s.appendChild(svg("rect", {x: cx(st.cell) + 10, y: cy(st.cell) + 15, width: C - 20,
      height: C - 22, fill: st.full ? "#fff3da" : "none", stroke: "#8a5a00", "stroke-width": 2.5,
      "data-kind": st.full ? "storage-full" : "storage-empty"}));
    if (st.full) s.appendChild(diamond(cx(st.cell) + C / 2, cy(st.cell) + C / 2 + 4, 8, "stored"));
  }
  for (const r of d.resources || []) s.appendChild(diamond(cx(r) + C - 14, cy(r) + 16, 8, "resource"));
  if (d.rover) {
    const x = cx(d.rover) + C / 2, y = cy(d.rover) + C / 2 + 4;
    s.appendChild(svg("circle", {cx: x, cy: y, r: C * 0.2, fill: "#1f6feb", stroke: "#0b3d91",
      "stroke-width": 2, "data-kind": "rover"}));
    if (d.loaded) s.appendChild(diamond(x, y, 6, "carried"));
  }
  return s;
}

function roverLegend(d) {
  return el("p", {"class": "legend"}, "● rover" + (d.loaded ? " (carrying a resource)" : "")
    + " · ◆ resource · ▭ storage · ◯ cell to observe (filled: observed) · shaded: visited");
}

function drawBlocks(d) {
  const B = 44, G = 14, P = 12;
  const stacks = d.stacks || [];
  const tallest = Math.max(3, ...stacks.map((t) => t.length)) + 1;
  const width = Math.max(3, stacks.length + 1) * (B + G) + 2 * P;
  const height = tallest * B + 2 * P + 30;
  const s = svg("svg", {width, height, role: "img", "aria-label": "block stacks"});
  const table = height - P - 10;
  s.appendChild(svg("line", {x1: P, y1: table, x2: width - P, y2: table, stroke: "#5b4636",
    "stroke-width": 4}));
  const block = (name, x, y) => {
    s.appendChild(svg("rect", {x, y, width: B, height: B - 2, rx: 4, fill: "#d7e6fb",
      stroke: "#2d5aa0", "stroke-width": 1.5, "data-kind": "block"}));
    s.appendChild(svg("text", {x: x + B / 2, y: y + B / 2 + 4, "text-anchor": "middle",
      "font-size": 13}, name));
  };
  stacks.forEach((stack, i) => {
    stack.forEach((name, level) => block(name, P + i * (B + G), table - (level + 1) * B));
  });
  const hx = P + stacks.length * (B + G);
  s.appendChild(svg("line", {x1: hx + B / 2, y1: 0, x2: hx + B / 2, y2: P + 8, stroke: "#555",
    "stroke-width": 3}));
  s.appendChild(svg("text", {x: hx + B / 2 + 6, y: P + 4, "font-size": 10, fill: "#5b6670"},
    d.holding ? "hand holds" : "hand (empty)"));
  if (d.holding) block(d.holding, hx, P + 10);
  return s;
}

// -- views -------------------------------------------------------------------------------
function updateProgress(p, v) {
  if (!p) return;
  const done = p.steps_answered, total = Math.max(p.steps_total, 1);
  $("progress-bar").style.width = Math.round(100 * done / total) + "%";
  let text = `${p.plans_done} of ${p.plans_total} plans done · ${done} of ${p.steps_total} steps`;
  if (v && v.plan) text = `Plan ${v.plan.index + 1} of ${p.plans_total} · ` + text;
  $("progress-text").textContent = text;
}

function option(group, value, label, index, checked) {
  const id = `${group}-${index}`;
  const lab = el("label", {"for": id, "class": value === "" ? "none" : ""});
  const box = el("input", {type: "checkbox", id, name: group, "data-task": value});
  box.checked = checked;
  box.addEventListener("change", () => exclusive(group, box));
  lab.appendChild(box);
  lab.appendChild(document.createTextNode(label + " "));
  lab.appendChild(el("kbd", {}, (group === "next" ? "⇧" : "") + String(index)));
  return lab;
}

// "none" excludes the tasks and the other way round
function exclusive(group, box) {
  if (!box.checked) return;
  const none = box.dataset.task === "";
  for (const other of document.querySelectorAll(`input[name=${group}]`)) {
    if (other !== box && ((other.dataset.task === "") !== none)) other.checked = false;
  }
}

function fillOptions(container, group, tasks, noneLabel, chosen) {
  clear(container);
  tasks.forEach((t, i) => container.appendChild(
    option(group, t, t, i + 1, chosen ? chosen.includes(t) : false)));
  container.appendChild(option(group, "", noneLabel, 0, chosen ? chosen.length === 0 : false));
}

function render(v) {
  view = v;
  updateProgress(v.progress, v);
  if (v.kind === "done") {
    show("done");
    $("done-text").textContent = `You labelled ${v.progress.plans_total} plans.`;
    return;
  }
  const tasks = v.plan.tasks;
  if (v.kind === "score") {
    show("score");
    $("score-title").textContent = `Plan ${v.plan.index + 1} (${v.plan.id}): your overall score`;
    drawState($("final"), v.after);
    const ol = $("all-actions"); clear(ol);
    for (const a of v.actions) ol.appendChild(el("li", {}, a));
    const box = $("score-options"); clear(box);
    for (let i = 1; i <= 10; i++) {
      const lab = el("label", {"for": "score-" + i});
      const r = el("input", {type: "radio", name: "score", id: "score-" + i, value: String(i)});
      r.checked = v.score === i;
      lab.appendChild(r); lab.appendChild(document.createTextNode(String(i)));
      box.appendChild(lab);
    }
    return;
  }
  show("step");
  const a0 = v.step === 0;
  $("step-title").textContent = a0
    ? `Plan ${v.plan.index + 1} (${v.plan.id}): the start`
    : `Plan ${v.plan.index + 1} (${v.plan.id}): step ${v.step} of ${v.plan.n}`;
  $("before-fig").hidden = a0 || !v.before || !v.before.atoms;
  drawState($("before"), v.before);
  $("after-caption").textContent = a0 ? "The start" : "After the new action";
  drawState($("after"), v.after);
  const goal = $("goal"); clear(goal);
  for (const g of v.plan.public_goal) goal.appendChild(el("li", {}, g));
  $("goal-box").hidden = v.plan.public_goal.length === 0;
  const ol = $("actions"); clear(ol);
  for (const a of v.previous_actions) ol.appendChild(el("li", {}, a));
  if (v.action !== null) ol.appendChild(el("li", {"class": "new"}, v.action));
  if (!v.previous_actions.length && v.action === null) ol.appendChild(el("li", {}, "(none yet)"));
  $("new-action-line").hidden = a0;
  $("new-action").textContent = v.action === null ? "" : v.action;
  $("current-set").hidden = a0;
  const ans = v.answer;
  fillOptions($("current-options"), "current", tasks, "can't explain", a0 ? null : ans && ans.current);
  fillOptions($("next-options"), "next", tasks, "can't tell / nothing left", ans && ans.next);
  $("back").disabled = v.step === 0;
  const first = document.querySelector(a0 ? "input[name=next]" : "input[name=current]");
  if (first) first.focus();
}

function chosen(group) {
  const boxes = [...document.querySelectorAll(`input[name=${group}]`)];
  if (!boxes.some((b) => b.checked)) return null;
  return boxes.filter((b) => b.checked && b.dataset.task !== "").map((b) => b.dataset.task);
}

function submitStep() {
  if (!view || view.kind !== "step") return;
  const current = view.step === 0 ? [] : chosen("current");
  const next = chosen("next");
  if (current === null) { message("Pick the task(s) of the new action, or \"can't explain\"."); return; }
  if (next === null) { message("Pick the task(s) you expect next, or \"can't tell / nothing left\"."); return; }
  const body = {plan: view.plan.id, step: view.step, current, next};
  load(() => api("POST", base() + "/answers", body));
}

function submitScore() {
  if (!view || view.kind !== "score") return;
  const r = document.querySelector("input[name=score]:checked");
  if (!r) { message("Pick a score from 1 to 10."); return; }
  load(() => api("POST", base() + "/scores", {plan: view.plan.id, score: Number(r.value)}));
}

function back() {
  if (!view || view.kind !== "step" || view.step === 0) return;
  const q = `?plan=${encodeURIComponent(view.plan.id)}&step=${view.step - 1}`;
  load(() => api("GET", base() + "/step" + q));
}

function toggle(group, index) {
  const boxes = document.querySelectorAll(`input[name=${group}]`);
  if (!boxes.length) return;
  const idx = index === 0 ? boxes.length - 1 : index - 1;
  if (idx >= boxes.length - (index === 0 ? 0 : 1)) return;
  const box = boxes[idx];
  if (box.closest("fieldset").hidden) return;
  box.checked = !box.checked;
  exclusive(group, box);
}

document.addEventListener("keydown", (e) => {
  if (!view || e.target.tagName === "INPUT" && e.target.type === "text") return;
  if (e.ctrlKey || e.altKey || e.metaKey) return;
  const m = /^Digit(\d)$/.exec(e.code) || /^Numpad(\d)$/.exec(e.code);
  if (view.kind === "step" && !$("step").hidden) {
    if (m) { e.preventDefault(); toggle(e.shiftKey ? "next" : "current", Number(m[1])); }
    else if (e.key === "Enter") { e.preventDefault(); submitStep(); }
    else if (e.key === "Backspace") { e.preventDefault(); back(); }
  } else if (view.kind === "score" && !$("score").hidden) {
    if (m) {
      e.preventDefault();
      const n = Number(m[1]) === 0 ? 10 : Number(m[1]);
      $("score-" + n).checked = true;
    } else if (e.key === "Enter") { e.preventDefault(); submitScore(); }
  }
});

$("answer-form").addEventListener("submit", (e) => { e.preventDefault(); submitStep(); });
$("score-form").addEventListener("submit", (e) => { e.preventDefault(); submitScore(); });
$("back").addEventListener("click", back);
$("join-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  try {
    const data = await api("POST", "/api/join", {name: $("name").value});
    me = {annotator: data.annotator, token: data.token, name: data.name};
    store.setItem("explicable.me", JSON.stringify(me));
    start();
  } catch (err) { message(err.message); }
});

function start() {
  $("who").textContent = "Annotator: " + me.name;
  load(() => api("GET", base() + "/next"));
}

try { me = JSON.parse(store.getItem("explicable.me") || "null"); } catch (e) { me = null; }
if (me && me.token) start(); else show("join");
