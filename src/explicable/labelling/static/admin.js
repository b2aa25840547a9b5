// The admin page: progress per plan and participant, agreement, exclusion, the export.
// The admin token comes in the link's fragment (#TOKEN), which browsers never send.
"use strict";

const $ = (id) => document.getElementById(id);
const token = decodeURIComponent(location.hash.slice(1));

function el(tag, attrs = {}, text = null) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== null) e.textContent = text;
  return e;
}

function clear(node) { while (node.firstChild) node.removeChild(node.firstChild); }

function message(text) { $("message").textContent = text || ""; $("message").hidden = !text; }

async function api(method, path, body) {
  const headers = {"Authorization": "Bearer " + token, "Accept": "application/json"};
  if (body !== undefined) headers["Content-Type"] = "application/json";
  let res;
  try {
    res = await fetch(path, {method, headers, body: body === undefined ? undefined : JSON.stringify(body)});
  } catch (e) { throw new Error("Cannot reach the study server (is it running?)"); }
  if (!res.ok) {
    let data = null;
    try { data = await res.json(); } catch (e) { data = null; }
    throw new Error((data && data.error) || ("The server answered " + res.status));
  }
  return res;
}

function fmt(x, digits = 3) { return x === null || x === undefined ? "n/a" : Number(x).toFixed(digits); }

async function refresh() {
  try {
    const s = await (await api("GET", "/api/admin/progress")).json();
    message("");
    $("title").textContent = "Admin: " + s.title;
    const active = s.annotators.filter((a) => !a.excluded && !a.withdrawn);
    $("summary").textContent = `${s.plans} plans · ${s.annotators.length} participants ` +
      `(${active.length} active, ${active.filter((a) => a.finished).length} finished) · ` +
      `${s.answers} answers stored · export counts the ${s.answer} answer of a step`;
    const k = s.fleiss_kappa, c = s.cronbach_alpha;
    $("agreement").textContent = `Fleiss' kappa on current labels: ${fmt(k.kappa)} over ${k.items} steps ` +
      `with 2+ answers · Cronbach's alpha (θ vs score): ${fmt(c.alpha)} over ${c.pairs} scored plans`;
    const plans = $("plans").tBodies[0]; clear(plans);
    for (const p of s.per_plan) {
      const tr = el("tr");
      for (const v of [p.id, p.assigned, p.labelled, p.scored]) tr.appendChild(el("td", {}, String(v)));
      plans.appendChild(tr);
    }
    const people = $("people").tBodies[0]; clear(people);
    for (const a of s.annotators) {
      const tr = el("tr", {"data-id": String(a.id)});
      if (a.excluded || a.withdrawn) tr.className = "out";
      const params = Object.entries(a.parameters || {}).map(([k2, v]) => k2 + "=" + v).join(" ");
      const status = a.withdrawn ? "withdrawn" : a.excluded ? "excluded" : a.finished ? "finished" : "working";
      const cells = [a.pseudonym, a.name, params, `${a.plans_labelled}/${a.plans}`, String(a.steps_answered),
        fmt(a.median_seconds, 1), `${a.attention_passed}/${a.attention_checked}`];
      for (const v of cells) tr.appendChild(el("td", {}, v));
      tr.appendChild(el("td", {"class": a.flags.length ? "flag" : ""}, a.flags.join(", ")));
      tr.appendChild(el("td", {"class": "status"}, status));
      const td = el("td");
      if (!a.withdrawn) {
        const b = el("button", {type: "button", "class": "exclude"}, a.excluded ? "Include" : "Exclude");
        b.addEventListener("click", async () => {
          try { await api("POST", "/api/admin/participants/" + a.id, {excluded: !a.excluded}); refresh(); }
          catch (e) { message(e.message); }
        });
        td.appendChild(b);
      }
      tr.appendChild(td);
      people.appendChild(tr);
    }
    const inv = await (await api("GET", "/api/admin/invitations")).json();
    $("invitations-box").hidden = !inv.invitations.length;
    const ul = $("invitations"); clear(ul);
    for (const i of inv.invitations) {
      const li = el("li", {}, location.origin + "/?invite=" + encodeURIComponent(i.token));
      if (i.used) li.appendChild(el("span", {"class": "muted"}, " (used)"));
      ul.appendChild(li);
    }
    $("updated").textContent = "updated " + new Date().toLocaleTimeString();
  } catch (e) { message(e.message); }
}

$("refresh").addEventListener("click", refresh);
$("download").addEventListener("click", async () => {
  try {
    const blob = await (await api("GET", "/api/admin/export")).blob();
    const a = el("a", {href: URL.createObjectURL(blob), download: "labels.jsonl"});
    document.body.appendChild(a); a.click(); a.remove();
  } catch (e) { message(e.message); }
});

if (!token) message("Open the admin link printed when the server started (it ends in #<token>).");
else { refresh(); setInterval(refresh, 10000); }
