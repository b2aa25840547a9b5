// The labelling page: consent and join, instructions, an unrecorded practice plan, then
// each plan step by step and its score; the completion code and debrief at the end.
// Text from the server is inserted with textContent / createTextNode; the study's pages
// come as HTML rendered server-side from Markdown with raw HTML escaped, and are parsed
// with DOMParser (never assigned as markup).
"use strict";

const SVGNS = "http://www.w3.org/2000/svg";
const store = window.localStorage;
const SECTIONS = ["intro", "instructions", "step", "score", "practice-done", "done",
  "withdraw-confirm", "bye"];
let me = null;        // {annotator, token, name, pseudonym}
let info = null;      // GET /api/study
let view = null;      // the view being shown
let practice = null;  // {plans, plan, step} while practising (nothing is sent)
let shownBefore = null;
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

function html(node, markup) {
  clear(node);
  const doc = new DOMParser().parseFromString(markup || "", "text/html");
  for (const child of [...doc.body.childNodes]) node.appendChild(document.importNode(child, true));
}

function show(section) {
  for (const id of SECTIONS) $(id).hidden = id !== section;
  $("account").hidden = !me || section === "bye";
}

function message(text, info_ = false) {
  const m = $("message");
  m.textContent = text || "";
  m.className = info_ ? "info" : "";
  m.hidden = !text;
}

// -- HTTP --------------------------------------------------------------------------------
async function api(method, path, body) {
  const headers = {"Accept": "application/json"};
  if (me) headers["Authorization"] = "Bearer " + me.token;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  let res;
  try {
    res = await fetch(path, {method, headers,
      body: body === undefined ? undefined : JSON.stringify(body)});
  } catch (e) {
    const err = new Error("Cannot reach the study server. Your answers so far are saved; " +
      "check your connection and try again in a moment.");
    err.status = 0;
    throw err;
  }
  let data = null;
  try { data = await res.json(); } catch (e) { data = null; }
  if (!res.ok) {
    const err = new Error((data && data.error) || ("The server answered " + res.status));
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
    if (e.status === 401 || e.status === 410) { forget(); show("intro"); message(e.message); }
    else message(e.message);
  } finally { busy = false; }
}

function forget() {
  me = null; store.removeItem("explicable.me"); $("who").textContent = "";
}

// -- drawing -----------------------------------------------------------------------------
function drawState(container, state) {
  clear(container);
  if (!state) return;
  const d = state.drawing || {kind: "none"};
  let pic = null;
  if (d.kind === "rover") pic = drawRover(d);
  else if (d.kind === "blocks") pic = drawBlocks(d);
  if (pic) {
    pic.setAttribute("aria-label", state.description || "picture of the state");
    container.appendChild(pic);
    if (d.kind === "rover") container.appendChild(roverLegend(d));
    container.appendChild(el("p", {"class": "sr-only"}, state.description || ""));
    return;
  }
  if (!state.atoms) { container.appendChild(el("p", {}, "(no state available)")); return; }
  const ul = el("ul", {"class": "atoms", "aria-label": "state atoms"});
  for (const a of state.atoms) ul.appendChild(el("li", {}, a));
  if (!state.atoms.length) ul.appendChild(el("li", {}, "(nothing holds)"));
  container.appendChild(ul);
}

function drawRover(d) {
  const C = 64, P = 6, w = d.width, h = d.height;
  const s = svg("svg", {width: w * C + 2 * P, height: h * C + 2 * P, role: "img"});
  const cx = (c) => P + c[0] * C, cy = (c) => P + c[1] * C;
  const key = (c) => c[0] + "," + c[1];
  const visited = new Set((d.visited || []).map(key));
  const diamond = (x, y, r, kind) => svg("path", {d: `M${x} ${y - r}L${x + r} ${y}L${x} ${y + r}L${x - r} ${y}Z`,
    fill: "#e89b0c", stroke: "#8a5a00", "data-kind": kind});
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
    s.appendChild(svg("rect", {x: P + x * C, y: P + y * C, width: C, height: C,
      fill: visited.has(x + "," + y) ? "#eef5ff" : "#ffffff", stroke: "#c7ced6"}));
    s.appendChild(svg("text", {x: P + x * C + 3, y: P + y * C + 11, "font-size": 9,
      fill: "#6b7680"}, "l" + (y * w + x)));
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
  return el("p", {"class": "legend", "aria-hidden": "true"}, "● rover" + (d.loaded ? " (carrying a resource)" : "")
    + " · ◆ resource · ▭ storage · ◯ cell to observe (filled: observed) · shaded: visited");
}

function drawBlocks(d) {
  const B = 44, G = 14, P = 12, LABEL = 96;
  const stacks = d.stacks || [];
  const tallest = Math.max(3, ...stacks.map((t) => t.length)) + 1;
  const hx = P + stacks.length * (B + G);                  // the hand's column
  const width = Math.max(3 * (B + G) + 2 * P, hx + B + LABEL + P);
  const height = tallest * B + 2 * P + 30;
  const s = svg("svg", {width, height, role: "img"});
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
  s.appendChild(svg("line", {x1: hx + B / 2, y1: 0, x2: hx + B / 2, y2: P + 8, stroke: "#555",
    "stroke-width": 3, "data-kind": "hand"}));
  s.appendChild(svg("text", {x: hx + B + 6, y: P + 4, "font-size": 10, fill: "#5b6670",
    "data-kind": "hand-label"}, d.holding ? "hand holds" : "hand (empty)"));
  if (d.holding) block(d.holding, hx, P + 10);
  return s;
}

// -- views -------------------------------------------------------------------------------
function updateProgress(p, v) {
  $("progress").hidden = !p;
  if (!p) { $("progress-text").textContent = ""; $("progress-bar").style.width = "0"; return; }
  const done = p.steps_answered, total = Math.max(p.steps_total, 1);
  $("progress-bar").style.width = Math.round(100 * done / total) + "%";
  let text = `${p.plans_done} of ${p.plans_total} plans done · ${done} of ${p.steps_total} steps`;
  if (v && v.plan) text = `Plan ${v.plan.index + 1} of ${p.plans_total} · ` + text;
  $("progress-text").textContent = text;
}

function option(group, value, label, index, checked, words) {
  const id = `${group}-${index}`;
  const lab = el("label", {"for": id, "class": value === "" ? "none" : ""});
  const box = el("input", {type: "checkbox", id, name: group, "data-task": value});
  box.checked = checked;
  box.addEventListener("change", () => exclusive(group, box));
  lab.appendChild(box);
  lab.appendChild(document.createTextNode(label + " "));
  if (words) lab.appendChild(el("span", {"class": "words"}, "(" + words + ") "));
  // keys 1-9 and 0 only: a task past the ninth has no key, so no hint
  if (index <= 9) lab.appendChild(el("kbd", {}, (group === "next" ? "⇧" : "") + String(index)));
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

function fillOptions(container, group, plan, noneLabel, chosen, locked) {
  clear(container);
  plan.tasks.forEach((t, i) => container.appendChild(
    option(group, t, t, i + 1, chosen ? chosen.includes(t) : false, (plan.task_words || {})[t])));
  container.appendChild(option(group, "", noneLabel, 0, chosen ? chosen.length === 0 : false));
  for (const b of container.querySelectorAll("input")) b.disabled = !!locked;
}

function actionItem(action, text, cls) {
  const li = el("li", cls ? {"class": cls} : {});
  if (text) { li.appendChild(document.createTextNode(text + " ")); li.appendChild(el("code", {}, action)); }
  else li.appendChild(document.createTextNode(action));
  return li;
}

function render(v) {
  view = v;
  updateProgress(practice ? null : v.progress, v);
  if (v.kind === "done") {
    show("done");
    $("done-text").textContent = `You labelled ${v.progress.plans_total} plans.`;
    const c = v.completion || {};
    $("completion").hidden = !c.code && !c.redirect;
    $("completion-code").textContent = c.code || "";
    $("completion-code").parentElement.hidden = !c.code;
    $("completion-link-line").hidden = !c.redirect;
    if (c.redirect) $("completion-link").setAttribute("href", c.redirect);
    html($("debrief"), v.debrief);
    return;
  }
  if (v.kind === "score") return renderScore(v);
  renderStep(v);
}

function renderScore(v) {
  show("score");
  $("score-practice-banner").hidden = !practice;
  $("score-title").textContent = `Plan ${v.plan.index + 1} of ${v.plan.of}: your overall score`;
  drawState($("final"), v.after);
  const ol = $("all-actions"); clear(ol);
  v.actions.forEach((a, i) => ol.appendChild(actionItem(a, (v.actions_text || [])[i])));
  const box = $("score-options"); clear(box);
  for (let i = 1; i <= 10; i++) {
    const lab = el("label", {"for": "score-" + i});
    const r = el("input", {type: "radio", name: "score", id: "score-" + i, value: String(i)});
    r.checked = v.score === i;
    lab.appendChild(r); lab.appendChild(document.createTextNode(String(i)));
    box.appendChild(lab);
  }
}

function renderStep(v) {
  show("step");
  const a0 = v.step === 0;
  $("practice-banner").hidden = !practice;
  const reviewing = !practice && v.step !== v.open_step;
  $("review-banner").hidden = !reviewing && !v.locked;
  $("review-banner").textContent = v.locked
    ? "You are looking back at an earlier step: its answer is kept as it was."
    : "You are looking back at this step: you may still change its answer.";
  const where = a0 ? "the start" : `step ${v.step} of ${v.plan.n}`;
  $("step-title").textContent = `Plan ${v.plan.index + 1} of ${v.plan.of}: ${where}`;
  $("instruction").hidden = !v.instruction;
  $("instruction").textContent = v.instruction || "";
  $("before-fig").hidden = a0 || !v.before || !v.before.atoms;
  drawState($("before"), v.before);
  $("after-caption").textContent = a0 ? "The start" : "After the new action";
  drawState($("after"), v.after);
  const ch = $("changes"); clear(ch);
  const changes = v.changes || {added: [], removed: []};
  for (const c of changes.added) ch.appendChild(el("li", {"class": "added"}, "now: " + (c.text || c.atom)));
  for (const c of changes.removed) ch.appendChild(el("li", {"class": "removed"}, "no longer: " + (c.text || c.atom)));
  $("changes-box").hidden = a0 || !(changes.added.length + changes.removed.length);
  const goal = $("goal"); clear(goal);
  v.plan.public_goal.forEach((g, i) => goal.appendChild(actionItem(g, (v.plan.goal_text || [])[i])));
  $("goal-box").hidden = v.plan.public_goal.length === 0;
  const ol = $("actions"); clear(ol);
  v.previous_actions.forEach((a, i) => ol.appendChild(actionItem(a, (v.previous_text || [])[i])));
  if (v.action !== null) ol.appendChild(actionItem(v.action, v.action_text, "new"));
  const none = !v.previous_actions.length && v.action === null;
  ol.hidden = none;
  $("no-actions").hidden = !none;
  $("new-action-line").hidden = a0;
  $("new-action-text").textContent = v.action_text || "";
  $("new-action").textContent = v.action === null ? "" : v.action;
  $("current-set").hidden = a0;
  const ans = v.answer;
  fillOptions($("current-options"), "current", v.plan, "can't explain", a0 ? null : ans && ans.current, v.locked);
  fillOptions($("next-options"), "next", v.plan, "can't tell / nothing left", ans && ans.next, v.locked);
  $("back").disabled = v.step === 0;
  $("submit").firstChild.textContent = v.locked ? "Back to the current step → " : "Next → ";
  const first = document.querySelector(a0 ? "input[name=next]" : "input[name=current]");
  if (first && !v.locked) first.focus();
}

function chosen(group) {
  const boxes = [...document.querySelectorAll(`input[name=${group}]`)];
  if (!boxes.some((b) => b.checked)) return null;
  return boxes.filter((b) => b.checked && b.dataset.task !== "").map((b) => b.dataset.task);
}

function submitStep() {
  if (!view || view.kind !== "step") return;
  if (view.locked) { load(() => api("GET", base() + "/next")); return; }
  const current = view.step === 0 ? [] : chosen("current");
  const next = chosen("next");
  if (current === null) { message("Pick the task(s) of the new action, or \"can't explain\"."); return; }
  if (next === null) { message("Pick the task(s) you expect next, or \"can't tell / nothing left\"."); return; }
  if (practice) { message(""); practiceAdvance(); return; }
  const body = {plan: view.plan.id, step: view.step, current, next, revision: view.revision};
  load(() => api("POST", base() + "/answers", body));
}

function submitScore() {
  if (!view || view.kind !== "score") return;
  const r = document.querySelector("input[name=score]:checked");
  if (!r) { message("Pick a score from 1 to 10."); return; }
  if (practice) { message(""); practiceAdvance(); return; }
  load(() => api("POST", base() + "/scores", {plan: view.plan.id, score: Number(r.value)}));
}

function back() {
  if (!view) return;
  const step = view.kind === "score" ? view.plan.n : view.step - 1;
  if (view.kind === "step" && view.step === 0) return;
  if (practice) { practice.step = step; renderPractice(); return; }
  const q = `?plan=${encodeURIComponent(view.plan.id)}&step=${step}`;
  load(() => api("GET", base() + "/step" + q));
}

// -- practice (nothing is sent) ------------------------------------------------------------
async function startPractice() {
  try {
    const data = await api("GET", "/api/practice");
    if (!data.plans.length) { startReal(); return; }
    practice = {plans: data.plans, plan: 0, step: 0};
    renderPractice();
  } catch (e) { message(e.message); }
}

function renderPractice() {
  const p = practice.plans[practice.plan];
  const n = p.plan.n;
  if (practice.step > n) render({...p.score, plan: p.plan, score: null});
  else render({...p.steps[practice.step], plan: p.plan, answer: null, revision: 0,
               locked: false, open_step: practice.step});
}

function practiceAdvance() {
  const p = practice.plans[practice.plan];
  practice.step += 1;
  if (practice.step > p.plan.n + 1) {
    practice.plan += 1; practice.step = 0;
    if (practice.plan >= practice.plans.length) {
      practice = null; view = null; show("practice-done"); updateProgress(null); return;
    }
  }
  renderPractice();
}

function startReal() {
  practice = null;
  load(() => api("GET", base() + "/next"));
}

// -- keys ----------------------------------------------------------------------------------
function toggle(group, index) {
  const boxes = document.querySelectorAll(`input[name=${group}]`);
  if (!boxes.length) return;
  const idx = index === 0 ? boxes.length - 1 : index - 1;
  if (idx >= boxes.length - (index === 0 ? 0 : 1)) return;
  const box = boxes[idx];
  if (box.closest("fieldset").hidden || box.disabled) return;
  box.checked = !box.checked;
  exclusive(group, box);
}

document.addEventListener("keydown", (e) => {
  if (!view || e.target.tagName === "INPUT" && e.target.type === "text") return;
  if (e.ctrlKey || e.altKey || e.metaKey) return;
  const m = /^Digit(\d)$/.exec(e.code) || /^Numpad(\d)$/.exec(e.code);
  if (view.kind === "step" && !$("step").hidden) {
    if (m) { e.preventDefault(); toggle(e.shiftKey ? "next" : "current", Number(m[1])); }
    else if (e.key === "Enter" && e.target.tagName !== "BUTTON") { e.preventDefault(); submitStep(); }
    else if (e.key === "Backspace") { e.preventDefault(); back(); }
  } else if (view.kind === "score" && !$("score").hidden) {
    if (m) {
      e.preventDefault();
      const n = Number(m[1]) === 0 ? 10 : Number(m[1]);
      $("score-" + n).checked = true;
    } else if (e.key === "Enter" && e.target.tagName !== "BUTTON") { e.preventDefault(); submitScore(); }
    else if (e.key === "Backspace") { e.preventDefault(); back(); }
  }
});

// -- joining, leaving ------------------------------------------------------------------------
function linkParams() {
  const q = new URLSearchParams(window.location.search);
  const params = {};
  for (const name of (info && info.url_parameters) || []) if (q.has(name)) params[name] = q.get(name);
  return {params, invitation: q.get("invite")};
}

function remember(data) {
  me = {annotator: data.annotator, token: data.token, name: data.name, pseudonym: data.pseudonym};
  store.setItem("explicable.me", JSON.stringify(me));
}

$("answer-form").addEventListener("submit", (e) => { e.preventDefault(); submitStep(); });
$("score-form").addEventListener("submit", (e) => { e.preventDefault(); submitScore(); });
$("back").addEventListener("click", back);
$("score-back").addEventListener("click", back);
$("practice-start").addEventListener("click", startPractice);
$("real-start").addEventListener("click", startReal);
$("practice-continue").addEventListener("click", startReal);
$("join-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  if (!$("agree").checked) { message("Please tick the box to agree before you start."); return; }
  const {params, invitation} = linkParams();
  const body = {params};
  if (info.ask_name) body.name = $("name").value;
  if (invitation) body.invitation = invitation;
  try {
    const data = await api("POST", "/api/join", body);
    remember(data);
    message("");
    whoami();
    if (data.resumed) startReal(); else instructions();
  } catch (err) { message(err.message); }
});

function whoami() {
  $("who").textContent = me ? "Participant: " + (me.name || me.pseudonym) : "";
}

function instructions() {
  show("instructions");
  updateProgress(null);
  const dl = $("task-words"); clear(dl);
  for (const t of info.tasks) {
    dl.appendChild(el("dt", {}, t.name));
    dl.appendChild(el("dd", {}, t.words || "(a task of the robot)"));
  }
  html($("instructions-extra"), info.instructions);
  $("practice-start").hidden = !info.practice;
}

$("logout").addEventListener("click", () => {
  const link = location.origin + "/#resume=" + me.annotator + ":" + me.token;
  forget(); practice = null; view = null;
  show("bye");
  $("bye-title").textContent = "You are logged out";
  $("bye-text").textContent = "Your answers so far are saved. The next person at this computer starts afresh.";
  $("resume-line").hidden = false;
  $("resume-link").textContent = "your link to continue (keep it private)";
  $("resume-link").setAttribute("href", link);
  updateProgress(null);
});

$("withdraw").addEventListener("click", () => { show("withdraw-confirm"); });
$("withdraw-no").addEventListener("click", () => {
  if (practice) renderPractice(); else startReal();
});
$("withdraw-yes").addEventListener("click", async () => {
  try {
    await api("POST", base() + "/withdraw");
    forget(); practice = null; view = null;
    show("bye");
    $("bye-title").textContent = "You have withdrawn";
    $("bye-text").textContent = "All your answers were deleted. Thank you for your time.";
    $("resume-line").hidden = true;
    updateProgress(null);
  } catch (err) { message(err.message); }
});

async function boot() {
  const hash = new URLSearchParams(location.hash.slice(1));
  if (hash.has("resume")) {
    const [id, token] = hash.get("resume").split(":");
    if (id && token) store.setItem("explicable.me", JSON.stringify({annotator: Number(id), token}));
    history.replaceState(null, "", location.pathname + location.search);
  }
  try { me = JSON.parse(store.getItem("explicable.me") || "null"); } catch (e) { me = null; }
  try {
    info = await api("GET", "/api/study");
  } catch (e) { show("intro"); message(e.message); return; }
  document.title = info.title;
  $("title").textContent = info.title;
  if (me && me.token) {
    try {
      const who = await api("GET", base());
      me.name = who.name; me.pseudonym = who.pseudonym;
      whoami(); startReal(); return;
    } catch (e) { forget(); if (e.status !== 401 && e.status !== 410) message(e.message); }
  }
  show("intro");
  updateProgress(null);
  html($("consent"), info.consent);
  $("estimate").textContent = `About ${info.minutes} minute${info.minutes === 1 ? "" : "s"}: ` +
    `${info.plans} plan${info.plans === 1 ? "" : "s"} to label` +
    (info.practice ? ", after a short practice plan." : ".");
  $("name-row").hidden = !info.ask_name;
  $("name").required = info.ask_name;
  if (info.full) { message("The study is full: no more participants are needed, thank you."); $("join-submit").disabled = true; }
  if (info.mode === "invite" && !linkParams().invitation) {
    message("This study is by invitation: please open the link you were given.");
    $("join-submit").disabled = true;
  }
}

boot();
