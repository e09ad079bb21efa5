// The live simulator's page: controls -> /api/render -> images and readouts.  Nothing here renders: every image
// and number comes from the server's renderers; the page strokes only the conic, from the ellipse the server
// derives from Theorem 3.4's quadratic form.
"use strict";

const $ = (id) => document.getElementById(id);
const DISPLAY = 384;  // CSS pixels of each frame

const app = {
  scene: null,          // /api/scene
  state: null,          // the controls' state
  seq: 0,               // the newest render request's number
  inflight: null,       // its AbortController
  pending: new Map(),   // seq -> performance.now() of the input that asked for it
  last: null,           // the last answer drawn
  lastProbe: null,
  latencies: [],        // ms from an input to its image drawn
  selfTest: null,
  renders: 0,
};
window.symrender = app;

function fmt(v, digits = 4) {
  if (v === null || v === undefined) return "—";
  if (typeof v !== "number") return String(v);
  if (v === 0) return "0";
  const a = Math.abs(v);
  return (a >= 1e4 || a < 1e-3) ? v.toExponential(digits - 1) : v.toPrecision(digits);
}

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

function fillSelect(select, values, chosen, label = (v) => v) {
  select.replaceChildren(...values.map((v) => el("option", { value: v, text: label(v) })));
  select.value = String(chosen);
}

// --- the state and its query string ---------------------------------------------------

function initialState() {
  const s = app.scene.state;
  const sphere = app.scene.spheres[s.sphere];
  return { sphere: s.sphere, x: sphere.center[0], y: sphere.center[1], z: sphere.center[2], r: sphere.radius,
           model: s.model, size: s.size, shadows: s.shadows, lights: s.lights.slice(), assembly: s.assembly,
           view: s.view, overlay: true };
}

function query(state, extra = {}) {
  const q = new URLSearchParams({
    sphere: state.sphere, x: state.x, y: state.y, z: state.z, r: state.r, model: state.model, size: state.size,
    shadows: state.shadows ? "1" : "0", lights: state.lights.map((on) => (on ? "1" : "0")).join(""),
    assembly: state.assembly, view: state.view, ...extra });
  return q.toString();
}

// --- controls ----------------------------------------------------------------------------

const SLIDER_NAMES = { x: "x", y: "y", z: "z", r: "radius" };

function sliderLabel(axis) {
  const s = app.scene.spheres[app.state.sphere];
  if (s.name === "B") return { x: "b_x", y: "b_y", z: "b_z", r: "R₂" }[axis];
  return `${s.name}.${SLIDER_NAMES[axis]}`;
}

function buildSliders() {
  const s = app.scene.spheres[app.state.sphere];
  const box = $("sliders");
  box.replaceChildren();
  for (const axis of ["x", "y", "z", "r"]) {
    const [lo, hi] = s.ranges[axis];
    const input = el("input", { type: "range", id: `slider-${axis}`, min: lo, max: hi, step: s.step,
                                value: app.state[axis], "aria-label": sliderLabel(axis) });
    const out = el("output", { id: `value-${axis}`, text: fmt(app.state[axis]) });
    input.addEventListener("input", () => {
      app.state[axis] = Number(input.value);
      out.textContent = fmt(app.state[axis]);
      requestRender();
    });
    box.append(el("label", { class: "slider" }, el("span", { text: sliderLabel(axis) }), input, out));
  }
}

function syncControls() {
  const st = app.state;
  $("sphere").value = String(st.sphere);
  for (const axis of ["x", "y", "z", "r"]) {
    const input = $(`slider-${axis}`);
    if (input) { input.value = st[axis]; $(`value-${axis}`).textContent = fmt(st[axis]); }
  }
  $("model").value = st.model;
  $("size").value = String(st.size);
  $("shadows").checked = st.shadows;
  st.lights.forEach((on, l) => { $(`light-${l}`).checked = on; });
  $("assembly").value = st.assembly;
  $("view").value = st.view;
  $("overlay").checked = st.overlay;
}

function buildControls() {
  const sc = app.scene;
  fillSelect($("sphere"), sc.spheres.map((_, k) => k), app.state.sphere, (k) => `sphere ${sc.spheres[k].name}`);
  $("sphere").addEventListener("change", () => {
    const k = Number($("sphere").value);
    const s = sc.spheres[k];
    Object.assign(app.state, { sphere: k, x: s.center[0], y: s.center[1], z: s.center[2], r: s.radius });
    buildSliders();
    requestRender();
  });
  buildSliders();
  fillSelect($("model"), sc.choices.model, app.state.model);
  const sizes = [];
  for (let n = sc.choices.size[0]; n <= sc.choices.size[1]; n += 64) sizes.push(n);
  fillSelect($("size"), sizes, app.state.size, (n) => `${n}²`);
  fillSelect($("assembly"), sc.choices.assembly, app.state.assembly);
  fillSelect($("view"), sc.choices.view, app.state.view,
             (v) => ({ image: "image", chambers: "visibility chambers", ulps: "|numeric − symbolic| in ulps" }[v]));
  const lights = $("lights");
  sc.lights.forEach((name, l) => {
    const box = el("input", { type: "checkbox", id: `light-${l}` });
    box.checked = app.state.lights[l];
    box.addEventListener("change", () => { app.state.lights[l] = box.checked; requestRender(); });
    lights.append(el("label", {}, box, ` light ${name}`));
  });
  $("shadows").checked = app.state.shadows;
  for (const [id, key, conv] of [["model", "model", String], ["size", "size", Number],
                                 ["assembly", "assembly", String], ["view", "view", String]]) {
    $(id).addEventListener("change", () => { app.state[key] = conv($(id).value); requestRender(); });
  }
  $("shadows").addEventListener("change", () => { app.state.shadows = $("shadows").checked; requestRender(); });
  $("overlay").addEventListener("change", () => { app.state.overlay = $("overlay").checked; drawConic(); });
  $("reset").addEventListener("click", () => resetState().then(() => {}));
  for (const id of ["numeric", "main"]) $(id).parentElement.addEventListener("click", (ev) => probeAt(ev));
}

// --- rendering ----------------------------------------------------------------------------

async function fetchJSON(url, signal) {
  const res = await fetch(url, { signal, cache: "no-store" });
  const doc = await res.json();
  if (!res.ok) throw new Error(doc.error || `${res.status} ${res.statusText}`);
  return doc;
}

// Ask for the current state; an older request still in flight is aborted, and an answer that is not the
// newest is dropped (the server also skips a render a later-arriving request overtook).  Resolves with the
// answer drawn, or null when a newer request of this page will answer instead.  Requests can reach the
// server out of order: an older one arriving after the newest makes the server skip the newest, and the
// older one's answer is dropped here, so the newest asks again rather than leave the page without a frame.
function requestRender(asked = performance.now()) {
  const seq = ++app.seq;
  app.pending.set(seq, asked);
  if (app.inflight) app.inflight.abort();
  const controller = new AbortController();
  app.inflight = controller;
  $("status").textContent = "rendering…";
  return fetchJSON(`/api/render?${query(app.state, { seq })}`, controller.signal)
    .then((doc) => {
      if (seq !== app.seq) return null;            // a newer request of this page answers
      if (doc.superseded) return requestRender(app.pending.get(seq));  // overtaken by an older request
      return show(doc, seq);
    })
    .catch((err) => {
      if (err.name === "AbortError") return null;
      $("status").textContent = `error: ${err.message}`;
      return null;
    });
}

async function show(doc, seq) {
  const started = app.pending.get(seq);
  for (const k of app.pending.keys()) if (k <= seq) app.pending.delete(k);
  const diag = $("diagnostics");
  if (doc.diagnostics) {
    diag.hidden = false;
    diag.replaceChildren(el("b", { text: "This state breaks a standing assumption; nothing was rendered:" }),
                         el("ul", {}, ...doc.diagnostics.map((m) => el("li", { text: m }))));
    $("views").classList.add("stale");
    $("status").textContent = "diagnostics: move a slider back";
    app.last = doc;
    return doc;
  }
  diag.hidden = true;
  $("views").classList.remove("stale");
  const numeric = $("numeric"), main = $("main");
  numeric.src = doc.numeric;
  main.src = doc.main;
  await Promise.all([numeric.decode(), main.decode()]);
  if (seq !== app.seq) return null;
  app.last = doc;
  app.renders += 1;
  drawConic();
  showReadouts(doc);
  if (app.renders === 1) {  // the page's load, not a slider step (and a headless screenshot's clock is virtual)
    $("status").textContent = `first frame: server ${doc.times_ms.server.toFixed(0)} ms; move a slider`;
    return doc;
  }
  const ms = performance.now() - started;
  app.latencies.push(ms);
  const sorted = app.latencies.slice(-50).sort((a, b) => a - b);
  $("status").textContent = `slider step → image drawn: ${ms.toFixed(0)} ms (median of the last ${sorted.length}: `
    + `${sorted[Math.floor(sorted.length / 2)].toFixed(0)} ms; server ${doc.times_ms.server.toFixed(0)} ms)`;
  return doc;
}

function drawConic() {
  for (const id of ["overlay-numeric", "overlay-main"]) {
    const canvas = $(id);
    canvas.width = DISPLAY; canvas.height = DISPLAY;
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, DISPLAY, DISPLAY);
    const c = app.last && app.last.conic;
    if (!app.state.overlay || !c || !c.ellipse) continue;
    const k = DISPLAY / app.last.size;
    ctx.strokeStyle = "#ffe14d"; ctx.lineWidth = 1.5; ctx.setLineDash([6, 4]);
    ctx.beginPath();
    ctx.ellipse(c.centre[0] * k, c.centre[1] * k, c.axes[0] * k, c.axes[1] * k, c.angle, 0, 2 * Math.PI);
    ctx.stroke();
  }
}

function row(label, value, id) {
  return el("tr", id ? { id } : {}, el("td", { text: label }), el("td", { text: value }));
}

function showReadouts(doc) {
  const L = doc.ledger;
  const arb = L.arbitration;
  const byBoundary = Object.entries(L.flips_by_boundary).map(([k, v]) => `${k}: ${v}`).join("; ") || "none";
  $("ledger").tBodies[0].replaceChildren(
    row("frame", `#${app.renders} (request ${doc.seq}, ${doc.size}² pixels)`, "ledger-frame"),
    row("interior max |ΔI|", `${fmt(L.interior_max)} (${fmt(L.interior_max_eps, 3)} eps) over `
        + `${L.interior_pixels.toLocaleString()} pixels`, "ledger-interior"),
    row("flips", String(L.flips), "ledger-flips"),
    row("flips by boundary", byBoundary, "ledger-boundaries"),
    row("exact arbitration", arb ? `numeric right ${arb.a_right}, symbolic right ${arb.b_right}, neither `
        + `${arb.neither}, tie ${arb.tie}` : `not arbitrated: ${L.flips} flips exceed ${L.max_arbitrated}`,
        "ledger-arbitration"),
    row(`NaN pixels (${L.assembly} assembly)`, String(L.nan_pixels), "ledger-nan"),
    row("render times", `numeric ${doc.times_ms.numeric.toFixed(1)} ms, symbolic `
        + `${doc.times_ms.symbolic.toFixed(1)} ms (${doc.backend} backend`
        + `${doc.compile_seconds ? `, compiled ${doc.compile_seconds.toFixed(1)} s` : ", no compile"}), census `
        + `${doc.times_ms.census.toFixed(1)} ms`, "ledger-times"));
  $("t-numeric").textContent = `${doc.times_ms.numeric.toFixed(1)} ms`;
  $("t-symbolic").textContent = `${doc.times_ms.symbolic.toFixed(1)} ms`;
  $("view-name").textContent = { image: "chamber expression; shadows by sign logic (no √)",
                                 chambers: "visibility chambers, flips in white",
                                 ulps: "|numeric − symbolic| in ulps, log scale, flips in white" }[app.state.view];
  $("order").textContent = `nearest first (decided once, Theorem 3.3c): ${doc.effects.order.join(", ")}`;
  $("simulated").replaceChildren(...doc.effects.simulated.map((t) => el("li", { text: t })));
  $("culled").replaceChildren(...(doc.effects.culled.length ? doc.effects.culled : ["nothing"])
    .map((t) => el("li", { text: t })));
  const c = doc.conic;
  $("conic").textContent = c.ellipse
    ? `Δ_${c.sphere} = 0 is an ellipse: Q_xx Q_yy − Q_xy² = ${fmt(c.det, 6)} = (|E − C|² − R²)((e − c_z)² − R²) `
      + `= ${fmt(c.factored, 6)} (${c.identity ? "equal exactly" : "NOT equal"}); centre (${fmt(c.centre[0])}, `
      + `${fmt(c.centre[1])}) px, semi-axes ${fmt(c.axes[0])} and ${fmt(c.axes[1])} px`
    : `Δ_${c.sphere} = 0 is not an ellipse here (Q_xx Q_yy − Q_xy² = ${fmt(c.det)})`;
  $("chambers").replaceChildren(...doc.chambers.map((ch) =>
    el("li", { text: `${ch.code}: ${ch.label} — ${ch.pixels.toLocaleString()} px` })));
}

// --- the probe ----------------------------------------------------------------------------

function signed(v, s) {
  return el("span", { class: s > 0 ? "pos" : s < 0 ? "neg" : "zero", text: `${fmt(v, 6)} (${s > 0 ? "+" : s < 0 ? "−" : "0"})` });
}

async function probeAt(ev) {
  if (!app.last || app.last.diagnostics) return;
  const rect = ev.currentTarget.getBoundingClientRect();
  const n = app.last.size;
  const i = Math.min(n - 1, Math.max(0, Math.floor((ev.clientX - rect.left) / rect.width * n)));
  const j = Math.min(n - 1, Math.max(0, Math.floor((ev.clientY - rect.top) / rect.height * n)));
  return probe(i, j);
}

async function probe(i, j) {
  const box = $("probe");
  box.textContent = `probing pixel (${i}, ${j})…`;
  try {
    const p = await fetchJSON(`/api/probe?${query(app.state, { i, j })}`);
    app.lastProbe = p;
    if (p.diagnostics) { box.textContent = "no render for this state (see the diagnostics)"; return p; }
    const t = el("table", { id: "probe-table" });
    t.append(row("pixel (column, row)", `(${p.pixel[0]}, ${p.pixel[1]})`),
             row("image plane (x, y)", `(${fmt(p.point[0], 8)}, ${fmt(p.point[1], 8)})`));
    for (const s of p.spheres) {
      t.append(el("tr", {}, el("td", { text: `Δ_${s.name}, t_${s.name}` }),
                  el("td", {}, signed(s.delta, Math.sign(s.delta)), ` t = ${fmt(s.t, 8)}`)));
    }
    for (const who of ["numeric", "symbolic", "exact"]) {
      const ch = p.chambers[who];
      t.append(row(`chamber (${who})`, `${ch.code}: ${ch.label}`, `probe-chamber-${who}`));
    }
    if (p.tie) t.append(row("tie", "a decision quantity is exactly 0 here"));
    for (const who of ["numeric", "symbolic", "exact"]) {
      t.append(row(`I (${who})`, p.colour[who].map((v) => fmt(v, 8)).join(", ")));
    }
    for (const s of p.shadows) {
      const cell = el("td");
      for (const k of ["delta_s", "b2", "ab"]) {
        cell.append(el("div", {}, `${{ delta_s: "Δs", b2: "b2", ab: "a2 + b2" }[k]} = `, signed(s.values[k], s.signs[k]),
                       `; exact sign ${s.exact.signs[k] > 0 ? "+" : s.exact.signs[k] < 0 ? "−" : "0"}`));
      }
      cell.append(el("div", { text: `certified: ${s.certified.blocked ? "blocked" : "lit"}, ${s.certified.route}; `
                                    + `exact oracle: ${s.exact.blocked ? "blocked" : "lit"}` }));
      t.append(el("tr", { class: "probe-shadow" }, el("td", { text: `${s.light} past ${s.blocker}` }), cell));
    }
    box.replaceChildren(t);
    return p;
  } catch (err) {
    box.textContent = `probe failed: ${err.message}`;
    return null;
  }
}

// --- the experiments ------------------------------------------------------------------------

async function resetState() {
  const overlay = app.state ? app.state.overlay : true;
  app.state = { ...initialState(), overlay };
  buildSliders();
  syncControls();
  return requestRender();
}

async function set(changes) {
  Object.assign(app.state, changes);
  syncControls();
  return requestRender();
}

function chamberSet(doc) { return doc.chambers.map((c) => c.code); }

const EXPERIMENTS = {
  1: async () => {
    const before = await resetState();
    const after = await set({ shadows: false });
    const ok = after.ledger.flips === 0;
    return [ok, `shadows off: ${after.ledger.flips} flips, interior max ${fmt(after.ledger.interior_max)} `
      + `(shadows on: ${before.ledger.flips} flips, ${fmt(before.ledger.interior_max)}); the chambers went from `
      + `${chamberSet(before).length} to ${chamberSet(after).length}`
      + (ok ? ": agreement untouched" : ": agreement changed")];
  },
  2: async (exp) => {
    const before = await resetState();
    const lights = app.state.lights.slice();
    lights[exp.set.light_off] = false;
    const after = await set({ lights });
    const a = chamberSet(before), b = chamberSet(after);
    const changed = a.join() !== b.join();
    return [changed, `chambers [${a.join(", ")}] → [${b.join(", ")}] (${a.length} → ${b.length}); `
      + `${after.ledger.flips} flips` + (changed ? ": the chamber set changed" : ": the chamber set did not change")];
  },
  3: async () => {
    await resetState();
    const s = app.scene.spheres[app.state.sphere];
    const [lo, hi] = s.ranges.x;
    const steps = 24, centres = [], shadows = [], times = [];
    for (let m = 0; m <= steps; m += 1) {
      const t0 = performance.now();
      const doc = await set({ x: lo + (hi - lo) * m / steps });
      if (!doc || doc.diagnostics) continue;
      times.push(performance.now() - t0);
      if (doc.conic.ellipse) centres.push(doc.conic.centre[0]);
      if (doc.shadow_centroid) shadows.push(doc.shadow_centroid[0]);
    }
    times.sort((a, b) => a - b);
    const moved = centres.length > 1 && centres[centres.length - 1] > centres[0];
    return [moved, `${times.length} renders; the ellipse's centre moved from column ${fmt(centres[0])} to `
      + `${fmt(centres[centres.length - 1])}, the shadow's centroid from ${fmt(shadows[0])} to `
      + `${fmt(shadows[shadows.length - 1])} (${shadows.length} frames with a shadow); median step `
      + `${times.length ? times[Math.floor(times.length / 2)].toFixed(0) : "—"} ms`];
  },
  4: async () => {
    await resetState();
    const doc = await set({ view: "chambers" });
    const n = doc.chambers.length;
    const possible = app.scene.spheres.length * 2 ** app.scene.lights.length + 1;
    return [n > 1, `${n} of the ${possible} possible chambers are in view; ${doc.ledger.flips} flips in white`];
  },
  5: async () => {
    await resetState();
    const regular = await set({ assembly: "regularized" });
    const raw = await set({ assembly: "raw" });
    const ok = raw.ledger.nan_pixels > 0 && regular.ledger.nan_pixels === 0;
    return [ok, `raw: ${raw.ledger.nan_pixels.toLocaleString()} NaN pixels (drawn magenta); regularized: `
      + `${regular.ledger.nan_pixels} NaN pixels` + (ok ? ": the identity is restored" : "")];
  },
};

function buildExperiments() {
  const list = $("experiments");
  for (const exp of app.scene.experiments) {
    const out = el("span", { class: "measured", id: `measured-${exp.id}` });
    const button = el("button", { type: "button", id: `try-${exp.id}`, text: `Try ${exp.id}` });
    button.addEventListener("click", async () => {
      for (const b of list.querySelectorAll("button")) b.disabled = true;
      out.className = "measured"; out.textContent = "running…";
      try {
        const [ok, text] = await EXPERIMENTS[exp.id](exp);
        out.className = `measured ${ok ? "ok" : "no"}`;
        out.textContent = `measured: ${text}`;
      } catch (err) {
        out.className = "measured no"; out.textContent = `failed: ${err.message}`;
      } finally {
        for (const b of list.querySelectorAll("button")) b.disabled = false;
      }
    });
    list.append(el("li", {}, button, el("b", { text: exp.title }), " — ",
                   el("span", { class: "claim", text: `the chapter: ${exp.claim}` }), out));
  }
}

// --- start ----------------------------------------------------------------------------------

async function selfTest() {
  const badge = $("selftest");
  try {
    const r = await fetchJSON("/api/selftest");
    app.selfTest = r;
    badge.className = `badge ${r.passed ? "pass" : "fail"}`;
    badge.textContent = `self-test ${r.passed ? "passed" : "FAILED"}: Theorem 3.1 on ${r.cases} random segments `
      + `(${r.blocked} blocked), the certified predicate agrees with exact arithmetic on ${r.certified_agree}, the `
      + `chapter's float formula on ${r.naive_agree} (${r.ms.toFixed(0)} ms)`;
  } catch (err) {
    badge.className = "badge fail";
    badge.textContent = `self-test could not run: ${err.message}`;
  }
}

async function start() {
  app.scene = await fetchJSON("/api/scene");
  app.state = initialState();
  buildControls();
  buildExperiments();
  await Promise.all([selfTest(), requestRender()]);
  document.body.dataset.ready = "1";
}

start().catch((err) => { $("status").textContent = `could not start: ${err.message}`; });
