// dynlift serve: the page. Plain JS, no libraries. It uses only the JSON API (/api/…).
// Real time: every change of the inputs gets a new sequence number; every request carries it
// (x-dynlift-seq, with this page's x-dynlift-client id), so the server refuses a superseded one
// before its search starts (409), and the page aborts the previous requests and shows an
// answer only while its sequence number and inputs are still those on screen.
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const FIELDS = ["stature", "mass", "sex", "age", "database", "weight", "depth", "height",
    "duration", "sz", "sy", "ez", "ey", "frequency", "work_duration", "coupling",
    "mw_percentile", "all_populations"];
  const NUMBERS = {
    stature: "stature", mass: "mass", weight: "box weight", depth: "box depth",
    height: "box height", duration: "duration", sz: "start z", sy: "start y", ez: "end z",
    ey: "end y", frequency: "NIOSH frequency", mw_percentile: "percentile for the heaviest box",
  };
  const DEBOUNCE_MS = 50; // stale requests are aborted and cancelled on the server anyway
  const RETRY_MS = 150; // after a 503 (every solve slot busy), while still current
  const MAX_RETRIES = 200;
  const OUTPUTS = ["answer", "bracket", "limiting", "capable", "joints", "niosh", "max-weight"];

  // Side view: world metres (z forward of the ankle, y up) to SVG pixels.
  const PX_PER_M = 200;
  const Z0 = -0.7;
  const Y1 = 2.4;
  const px = (z) => (z - Z0) * PX_PER_M;
  const py = (y) => (Y1 - y) * PX_PER_M;
  const SVG_NS = "http://www.w3.org/2000/svg";

  const state = {
    client: "p" + Math.random().toString(36).slice(2, 12) + Date.now().toString(36),
    seq: 0,
    timer: null,
    waitingSeq: -1, // the sequence number whose compute() waits for its pause, if any
    controller: null,
    answers: null, // the answers of the inputs on screen, for the JSON download
    dragging: false, // a box is being dragged: answers are the quick direct search's
    provisionalSeq: -1, // the last inputs answered provisionally (certified on letting go)
    provisionalPending: Promise.resolve(), // settles when their direct search has answered
  };

  function num(id) {
    const v = $(id).valueAsNumber;
    return Number.isFinite(v) ? v : NaN;
  }

  // The task on screen, as the API's Task JSON (docs/TASK_FORMAT.md), or an error message.
  function screenTask() {
    for (const id of Object.keys(NUMBERS)) {
      if (!Number.isFinite(num(id))) return { error: "enter a number for " + NUMBERS[id] };
    }
    const subject = { stature_m: num("stature"), mass_kg: num("mass"), sex: $("sex").value };
    if ($("age").value !== "") subject.age_years = Number($("age").value);
    const task = {
      name: "page",
      subject,
      box: { weight_n: num("weight"), depth_m: num("depth"), height_m: num("height") },
      lift: {
        duration_s: num("duration"),
        hand_start: { z_m: num("sz"), y_m: num("sy") },
        hand_end: { z_m: num("ez"), y_m: num("ey") },
      },
      niosh: {
        frequency_lifts_per_min: num("frequency"),
        work_duration: $("work_duration").value,
        coupling: $("coupling").value,
        asymmetry_deg: 0,
      },
    };
    if ($("database").value !== "") task.strength = { database: $("database").value };
    const p = num("mw_percentile");
    if (!(p >= 1 && p <= 99)) return { error: "the percentile for the heaviest box is 1–99" };
    return { task, mwPercentile: p, all: $("all_populations").checked };
  }

  // Everything the answers depend on.
  function keyOf(t) {
    return t.task ? JSON.stringify({ task: t.task, mw: t.mwPercentile, all: t.all }) : null;
  }
  const currentKey = () => keyOf(screenTask());

  // z of a percentile (%), Acklam's rational approximation (relative error < 1.2e-9).
  function zOfPercentile(pct) {
    const p = pct / 100;
    const a = [-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
      1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00];
    const b = [-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
      6.680131188771972e+01, -1.328068155288572e+01];
    const c = [-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
      -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00];
    const d = [7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
      3.754408661907416e+00];
    const lo = 0.02425;
    if (p < lo) {
      const q = Math.sqrt(-2 * Math.log(p));
      return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    }
    if (p > 1 - lo) return -zOfPercentile(100 - pct);
    const q = p - 0.5;
    const r = q * q;
    return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
      (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }

  // ---- drawing helpers ------------------------------------------------------------------
  function el(name, attrs, parent) {
    const e = document.createElementNS(SVG_NS, name);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  }
  function html(tag, text, parent, cls) {
    const e = document.createElement(tag);
    if (text !== undefined && text !== null) e.textContent = text;
    if (cls) e.className = cls;
    if (parent) parent.appendChild(e);
    return e;
  }
  const fmt = (x, d) => (x === null || x === undefined || !Number.isFinite(Number(x)) ? "–" : Number(x).toFixed(d));
  const words = (s) => String(s).replace(/_/g, " ");

  function drawGrid() {
    const g = $("grid");
    g.textContent = "";
    for (let y = 0; y <= 2.2; y += 0.5) {
      el("line", { x1: 0, x2: 440, y1: py(y), y2: py(y), class: y === 0 ? "floor" : "gridline" }, g);
      el("text", { x: 2, y: py(y) - 2, class: "gridlabel" }, g).textContent = y.toFixed(1) + " m";
    }
    for (let z = -0.5; z <= 1.5; z += 0.5) {
      el("line", { x1: px(z), x2: px(z), y1: py(0), y2: py(0) + 6, class: "gridline" }, g);
      el("text", { x: px(z) + 2, y: py(0) + 16, class: "gridlabel" }, g).textContent = "z " + z.toFixed(1);
    }
  }

  // A standing worker of the stature on screen (segment proportions after Drillis & Contini),
  // facing +z, the ankle at z = 0: a reference for reach, not the predicted motion.
  function drawBody() {
    const h = Number.isFinite(num("stature")) ? num("stature") : 1.75;
    const g = $("body");
    g.textContent = "";
    const p = (z, y) => px(z * h) + "," + py(y * h);
    el("polyline", {
      class: "bodyline",
      points: [p(0.1, 0), p(-0.045, 0), p(0, 0.039), p(0, 0.285), p(-0.01, 0.53), p(0, 0.818), p(0, 0.87)].join(" "),
    }, g);
    el("polyline", { class: "bodyline", points: [p(0, 0.818), p(0.01, 0.63), p(0.02, 0.485)].join(" ") }, g);
    el("circle", { class: "head", cx: px(0), cy: py(0.935 * h), r: 0.065 * h * PX_PER_M }, g);
  }

  function boxSize() {
    const d = num("depth");
    const h = num("height");
    return [Number.isFinite(d) ? d : 0.3, Number.isFinite(h) ? h : 0.25];
  }

  function placeBox(id, z, y) {
    const [depth, height] = boxSize();
    const [rect, dot, label] = $(id).children;
    rect.setAttribute("x", px(z - depth / 2));
    rect.setAttribute("y", py(y + height));
    rect.setAttribute("width", Math.max(depth * PX_PER_M, 2));
    rect.setAttribute("height", Math.max(height * PX_PER_M, 2));
    dot.setAttribute("cx", px(z));
    dot.setAttribute("cy", py(y));
    label.setAttribute("x", px(z - depth / 2) + 3);
    label.setAttribute("y", py(y + height) + 13);
  }

  function drawBoxes() {
    const [sz, sy, ez, ey] = ["sz", "sy", "ez", "ey"].map(num);
    if (![sz, sy, ez, ey].every(Number.isFinite)) return;
    placeBox("box-start", sz, sy);
    placeBox("box-end", ez, ey);
    const path = $("path");
    path.setAttribute("x1", px(sz));
    path.setAttribute("y1", py(sy));
    path.setAttribute("x2", px(ez));
    path.setAttribute("y2", py(ey));
  }

  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
  const round = (v) => Math.round(v / 0.005) * 0.005;

  function setHand(which, z, y) {
    $(which + "z").value = round(clamp(z, -1, 1.5)).toFixed(3);
    $(which + "y").value = round(clamp(y, 0, 2.5)).toFixed(3);
    changed();
  }

  function makeDraggable(id, which) {
    const g = $(id);
    const svg = $("figure");
    const toWorld = (ev) => {
      const pt = svg.createSVGPoint();
      pt.x = ev.clientX;
      pt.y = ev.clientY;
      const m = svg.getScreenCTM();
      const q = m ? pt.matrixTransform(m.inverse()) : pt;
      return [q.x / PX_PER_M + Z0, Y1 - q.y / PX_PER_M];
    };
    let offset = null;
    g.addEventListener("pointerdown", (ev) => {
      const [z, y] = toWorld(ev);
      offset = [num(which + "z") - z, num(which + "y") - y];
      if (g.setPointerCapture && ev.pointerId !== undefined) {
        try { g.setPointerCapture(ev.pointerId); } catch (e) { /* synthetic pointer */ }
      }
      g.classList.add("dragging");
      state.dragging = true;
      ev.preventDefault();
    });
    g.addEventListener("pointermove", (ev) => {
      if (!offset) return;
      const [z, y] = toWorld(ev);
      setHand(which, z + offset[0], y + offset[1]);
    });
    const end = () => {
      if (!offset) return;
      offset = null;
      g.classList.remove("dragging");
      state.dragging = false;
      // While the box moved, the inputs were answered by the direct search alone; if the
      // last ones were, the certified search follows, for the same inputs. It waits for that
      // direct search to end rather than aborting it: the server's certified search then
      // starts from its minimum instead of searching again (docs/API.md).
      if (state.provisionalSeq === state.seq) {
        setStatus("certifying…", "computing");
        certifyAfter(state.provisionalPending, state.seq);
      } else if (state.waitingSeq === state.seq) {
        // Let go within the pause after the last move: answered as a typed change (the
        // direct search at once, certified after the pause).
        schedule(0, "computing…", true);
      }
    };
    g.addEventListener("pointerup", end);
    g.addEventListener("pointercancel", end);
    g.addEventListener("keydown", (ev) => {
      const d = { ArrowLeft: [-0.01, 0], ArrowRight: [0.01, 0], ArrowUp: [0, 0.01], ArrowDown: [0, -0.01] }[ev.key];
      if (!d) return;
      ev.preventDefault();
      setHand(which, num(which + "z") + d[0], num(which + "y") + d[1]);
    });
  }

  // ---- the API --------------------------------------------------------------------------
  class ApiError extends Error {
    constructor(message, status) {
      super(message);
      this.status = status;
    }
  }
  class Superseded extends Error {}

  const sleep = (ms, signal) => new Promise((resolve, reject) => {
    const t = setTimeout(resolve, ms);
    signal.addEventListener("abort", () => { clearTimeout(t); reject(new DOMException("aborted", "AbortError")); });
  });

  // POST a JSON request for the inputs of `ctx`; a 503 (every solve slot busy) is retried
  // while the request is current; a 409 means the server knows of newer inputs.
  async function post(path, body, ctx) {
    const headers = { "content-type": "application/json" };
    if (ctx.seq !== undefined) {
      headers["x-dynlift-client"] = state.client;
      headers["x-dynlift-seq"] = String(ctx.seq);
    }
    for (let attempt = 0; ; attempt++) {
      if (ctx.seq !== undefined && !isCurrent(ctx)) throw new Superseded("superseded");
      const started = performance.now();
      const r = await fetch(path, { method: "POST", headers, body: JSON.stringify(body), signal: ctx.signal });
      if (r.status === 503 && attempt < MAX_RETRIES) {
        await r.text().catch(() => "");
        await sleep(RETRY_MS, ctx.signal);
        continue;
      }
      if (r.status === 409) throw new Superseded("superseded");
      if (!r.ok) {
        const j = await r.json().catch(() => ({ error: r.status + " " + r.statusText }));
        throw new ApiError(j.error || r.statusText, r.status);
      }
      const ms = performance.now() - started;
      const cache = r.headers.get("x-dynlift-cache");
      if (ctx.raw) return { blob: await r.blob(), ms, cache, name: r.headers.get("content-disposition") };
      return { json: await r.json(), ms, cache };
    }
  }

  const isCurrent = (ctx) => ctx.seq === state.seq && ctx.key === currentKey();

  // ---- answers --------------------------------------------------------------------------
  function describePercentile(r) {
    const who = r.population ? r.population.label : "the population";
    const kind = r.status.kind;
    if (kind === "found") {
      return `This lift needs strength percentile ${fmt(r.percentile, 1)} % (z = ${fmt(r.z, 3)}): ` +
        `${fmt(r.capable_percent, 1)} % of ${who} are strong enough.`;
    }
    if (kind === "feasible_at_lower_bound") {
      return `Possible already at the lowest strength searched (z ≤ ${r.z === null || r.z === undefined ? "−3" : fmt(r.z, 2)}): practically all of ${who} are strong enough.`;
    }
    if (kind === "infeasible_at_upper_bound") {
      return `No strength up to the strongest searched (z = 5) makes this lift possible (most violated: ${words(r.status.blocking)}).`;
    }
    return `The search could not decide: ${r.status.reason || kind}.`;
  }

  function describeBracket(r) {
    if (!r.bracket) return r.certainty || "";
    return `z* lies in [${fmt(r.bracket.z_lo, 3)}, ${fmt(r.bracket.z_hi, 3)}] (tolerance ${fmt(r.bracket.tolerance, 3)}; ` +
      `${r.method} search, ${r.solves} solves in ${fmt(r.time_s, 2)} s).`;
  }

  function table(parent, caption, head, rows) {
    const t = html("table", null, parent);
    if (caption) html("caption", caption, t);
    const tr = html("tr", null, html("thead", null, t));
    for (const h of head) html("th", h, tr);
    const tb = html("tbody", null, t);
    for (const row of rows) {
      const r = html("tr", null, tb);
      for (const c of row) html("td", c, r);
    }
    return t;
  }

  function showLimiting(e, r) {
    const lim = r.limiting || [];
    if (!lim.length) {
      html("p", "No strength limit binds in the motion at z*.", e);
      return;
    }
    table(e, "Limiting joints at z* (where a strength limit binds)", ["joint", "direction", "limit", "from, s", "to, s"],
      lim.map((a) => [a.joint, a.direction, a.limit, fmt(a.start_s, 2), fmt(a.end_s, 2)]));
  }

  function showCapable(e, r) {
    const rows = r.populations.map((p) => [
      `${p.population.sex} ${p.population.age}`,
      p.capable_percent === null || p.capable_percent === undefined ? "search failed" : fmt(p.capable_percent, 1) + " %",
      p.z === null || p.z === undefined ? "–" : fmt(p.z, 3),
      p.used ? p.used.database : "",
    ]);
    const t = table(e, "Capable: the share strong enough", ["population", "capable", "z*", "database"], rows);
    // The unrounded shares and z*, for the browser test's comparison with the CLI.
    e.dataset.shares = JSON.stringify(r.populations.map((p) => [p.capable_percent, p.z]));
    if (r.workforce) html("p", `Workforce: ${fmt(r.workforce.capable_percent, 1)} %`, e);
    return t;
  }

  function showJoints(e, r) {
    const pj = r.per_joint || [];
    table(e, "Each joint's own required z (the others unlimited)", ["joint", "required z", "percentile"],
      pj.map((j) => [j.joint, j.z === null || j.z === undefined ? "–" :
        (j.at_lower_bound ? "≤ " + fmt(j.z, 3) + " (not limiting)" : fmt(j.z, 3)),
        j.z === null || j.z === undefined ? "–" : fmt(100 * normalCdf(j.z), 1) + " %"]));
  }

  function normalCdf(z) {
    // Abramowitz & Stegun 7.1.26 on erf, |error| < 1.5e-7: for display only.
    const x = Math.abs(z) / Math.SQRT2;
    const t = 1 / (1 + 0.3275911 * x);
    const y = 1 - (((((1.061405429 * t - 1.453152027) * t) + 1.421413741) * t - 0.284496736) * t + 0.254829592) * t * Math.exp(-x * x);
    return z >= 0 ? 0.5 * (1 + y) : 0.5 * (1 - y);
  }

  function showNiosh(e, r) {
    const li = r.lifting_index === null ? "∞" : fmt(r.lifting_index, 2);
    const p = html("p", `NIOSH (revised equation): RWL ${fmt(r.rwl_kg, 1)} kg at the ${r.governing}, ` +
      `lifting index ${li} (load ${fmt(r.input.load_kg, 1)} kg, ${fmt(r.input.frequency_lifts_per_min, 1)} lift/min, ` +
      `${r.input.work_duration}, ${r.input.coupling} coupling).`, e);
    p.id = "niosh-sentence";
    p.dataset.rwlKg = String(r.rwl_kg);
    p.dataset.li = r.lifting_index === null ? "inf" : String(r.lifting_index);
    const m = ["hm", "vm", "dm", "am", "fm", "cm"];
    table(e, null, ["end", "RWL, kg", "LI"].concat(m.map((k) => k.toUpperCase())),
      [["origin", r.origin], ["destination", r.destination]].map(([n, x]) =>
        [n, fmt(x.rwl_kg, 1), x.lifting_index === null ? "∞" : fmt(x.lifting_index, 2)].concat(m.map((k) => fmt(x[k], 3)))));
  }

  function describeMaxWeight(r, pct, z) {
    if (r.max_weight_n === null || r.max_weight_n === undefined) {
      const b = r.blocking_without_box;
      return `Heaviest box at percentile ${fmt(pct, 0)} (z = ${fmt(z, 3)}): none, not even an empty-handed lift` +
        (b ? ` (most violated: ${words(b[0])})` : "") + ".";
    }
    return `Heaviest box at percentile ${fmt(pct, 0)} (z = ${fmt(z, 3)}): ${fmt(r.max_weight_n, 1)} N (${fmt(r.max_weight_n / 9.81, 1)} kg).`;
  }

  // Fill output `id` for the inputs of `ctx` only if they are still those on screen.
  function show(id, ctx, fill) {
    if (!isCurrent(ctx)) return false;
    const e = $(id);
    e.textContent = "";
    if (typeof fill === "string") e.textContent = fill;
    else fill(e);
    e.dataset.for = ctx.task;
    e.dataset.seq = String(ctx.seq);
    return true;
  }

  function setStatus(text, cls) {
    const s = $("status");
    s.textContent = text;
    s.className = "status " + (cls || "");
    $("answer-box").classList.toggle("computing", cls === "computing");
    $("answer-box").classList.toggle("provisional", cls === "provisional");
  }

  function clearAnswers() {
    for (const id of OUTPUTS) {
      $(id).textContent = "";
      delete $(id).dataset.for;
      delete $(id).dataset.provisional;
      delete $(id).dataset.seq;
      delete $(id).dataset.shares;
    }
    state.answers = null;
    clearMotion();
  }

  async function compute(seq, early) {
    if (state.waitingSeq === seq) state.waitingSeq = -1;
    const t = screenTask();
    if (state.controller) state.controller.abort();
    state.controller = new AbortController();
    if (t.error) {
      setStatus(t.error, "error");
      return;
    }
    const ctx = { seq, key: keyOf(t), task: JSON.stringify(t.task), signal: state.controller.signal };
    $("task-json").textContent = JSON.stringify(t.task, null, 2);
    // The status is schedule()'s ("computing…", or "certifying…" after a provisional answer).
    const answers = { task: t.task };
    const times = [];
    const failed = (e) => {
      if (e.name === "AbortError" || e instanceof Superseded || !isCurrent(ctx)) return;
      setStatus(e.message, "error");
    };
    post("/api/niosh", { task: t.task }, ctx)
      .then((r) => { answers.niosh = r.json; show("niosh", ctx, (e) => showNiosh(e, r.json)); })
      .catch(() => {}); // NIOSH errors repeat the percentile's
    // Times are the server's own (the search's wall time), or "cached".
    const took = (r) => (r.cache === "hit" ? "cached" : `${fmt(r.json.time_s, 2)} s`);
    const showAnswer = (p, provisional) => {
      const lead = !provisional ? "" : early ? "Provisional, until the certified search answers: " :
        "Provisional, while the box moves: ";
      if (!show("answer", ctx, lead + describePercentile(p.json))) return false;
      const a = $("answer");
      a.dataset.z = p.json.z === null || p.json.z === undefined ? "" : String(p.json.z);
      a.dataset.percentile = p.json.percentile === null || p.json.percentile === undefined ? "" : String(p.json.percentile);
      a.dataset.provisional = provisional ? "1" : "0";
      return true;
    };
    // While a box is dragged, only the direct search (the certified search's first step,
    // about half its time): the certified search runs when the box is let go (certify()).
    // After a typed change (`early`), the direct search at once, and the certified search
    // after the pause, once the direct search has answered: the server starts it from that
    // search's minimum, so the pause is not lost.
    if (state.dragging || early) {
      state.provisionalSeq = seq;
      const asked = post("/api/percentile", { task: t.task, per_joint: false, method: "direct" }, ctx);
      const pending = asked.then(() => {}, () => {});
      state.provisionalPending = pending;
      if (early) setTimeout(() => certifyAfter(pending, seq), DEBOUNCE_MS);
      try {
        const p = await asked;
        if (!showAnswer(p, true)) return;
        show("bracket", ctx, `Not certified: the direct search alone (${took(p)}), a local search; ` +
          (early ? "the certified search follows." : "the certified search runs when you let go of the box."));
        show("limiting", ctx, (e) => showLimiting(e, p.json));
        if (state.dragging) {
          setStatus(`provisional answer (direct search ${took(p)}); let go of the box to certify it`, "provisional");
        } else {
          setStatus(`provisional answer (direct search ${took(p)}); certifying…`, "provisional");
        }
      } catch (e) {
        failed(e);
      }
      return;
    }
    try {
      const p = await post("/api/percentile", { task: t.task, per_joint: false }, ctx);
      times.push(`percentile search ${took(p)}`);
      if (!showAnswer(p, false)) return;
      show("bracket", ctx, describeBracket(p.json));
      show("limiting", ctx, (e) => showLimiting(e, p.json));
      answers.percentile = p.json;
      setStatus(times.join(", ") + "; motion, capable shares, joints, heaviest box computing…", "computing");
      const pred = p.json.prediction;
      if (pred && pred.x) {
        post("/api/motion", { task: t.task, z: pred.z, x: pred.x }, ctx)
          .then((m) => { if (isCurrent(ctx)) showMotion(m.json, pred, ctx); })
          .catch(failed);
      }
      const c = await post("/api/capable", { task: t.task, all: t.all, per_joint: false }, ctx);
      times.push(`capable ${c.cache === "hit" ? "cached" : "done"}`);
      if (!show("capable", ctx, (e) => showCapable(e, c.json))) return;
      answers.capable = c.json;
      // One search after the other: asked at once they share the same two cores and each
      // joint's own z came no sooner (BENCHMARKS.md, "The web app, fourth session").
      const j = await post("/api/percentile", { task: t.task, per_joint: true }, ctx);
      times.push(`joints ${took(j)}`);
      if (!show("joints", ctx, (e) => showJoints(e, j.json))) return;
      answers.per_joint = j.json.per_joint;
      const z = zOfPercentile(t.mwPercentile);
      const mw = await post("/api/max-weight", { task: t.task, z }, ctx);
      times.push(`heaviest box ${took(mw)}`);
      if (!show("max-weight", ctx, describeMaxWeight(mw.json, t.mwPercentile, z))) return;
      answers.max_weight = mw.json;
      if (isCurrent(ctx)) {
        state.answers = answers;
        setStatus(times.join(", "), "done");
      }
    } catch (e) {
      failed(e);
    }
  }

  // Every change: a new sequence number, redraw at once, hide the answers of the old inputs.
  // A drag's positions are computed after a short pause (only the latest are sent); any other
  // change asks the direct search at once and certifies after the pause (compute()).
  function changed() {
    drawBody();
    drawBoxes();
    clearAnswers();
    if (state.dragging) schedule(DEBOUNCE_MS, "computing…");
    else schedule(0, "computing…", true);
  }

  // The inputs on screen were answered provisionally during a drag: answer them again with
  // the certified search (a new sequence number supersedes the provisional requests; the
  // provisional answer stays on screen, marked, until the certified one replaces it).
  function certify() {
    schedule(0, "certifying…");
  }

  // certify() once `pending` (the direct search of the inputs of sequence number `seq`) has
  // settled, unless the inputs changed meanwhile or a drag began.
  function certifyAfter(pending, seq) {
    pending.then(() => {
      if (state.seq === seq && !state.dragging) certify();
    });
  }

  // A new sequence number (older requests are aborted and their answers no longer shown), and
  // compute() for it after `delayMs` (`early`: the direct search first, see compute()), saying
  // `status` meanwhile.
  function schedule(delayMs, status, early = false) {
    state.seq += 1;
    const seq = state.seq;
    if (state.controller) state.controller.abort();
    setStatus(status, "computing");
    clearTimeout(state.timer);
    state.waitingSeq = seq;
    state.timer = setTimeout(() => compute(seq, early), delayMs);
  }

  // ---- the predicted lift: animation and plots --------------------------------------------
  const anim = { motion: null, stature: 1.75, frame: 0, playing: true, advanced: 0, timer: 0, active: [] };

  function clearMotion() {
    anim.motion = null;
    clearInterval(anim.timer);
    const g = $("anim");
    g.dataset.frameCount = "0";
    g.dataset.frame = "0";
    g.classList.add("hidden");
    $("anim-time").textContent = "no motion yet";
    $("torque-plots").textContent = "";
    $("grf-plots").textContent = "";
    delete $("torque-plots").dataset.for;
  }

  const pts = (list) => list.map((p) => px(p[0]) + "," + py(p[1])).join(" ");

  function drawFrame(i) {
    const m = anim.motion;
    if (!m) return;
    const b = m.body[i];
    $("stick-leg").setAttribute("points", pts([b.ankle, b.knee, b.hip, b.shoulder]));
    $("stick-foot").setAttribute("points", pts([b.heel, b.mtp, b.toe, b.mtp, b.ankle, b.heel]));
    $("stick-arm").setAttribute("points", pts([b.shoulder, b.elbow, b.hand]));
    const dz = b.shoulder[0] - b.hip[0];
    const dy = b.shoulder[1] - b.hip[1];
    const len = Math.hypot(dz, dy) || 1;
    // The stature the motion was computed for, not the input (which may be mid-edit).
    const headR = 0.11 * anim.stature / 1.75;
    const head = $("stick-head");
    head.setAttribute("cx", px(b.shoulder[0] + dz / len * headR * 1.5));
    head.setAttribute("cy", py(b.shoulder[1] + dy / len * headR * 1.5));
    head.setAttribute("r", headR * PX_PER_M * 0.8);
    const bx = m.box;
    const r = $("stick-box");
    const bottom = b.hand[1] - bx.grip_height_m;
    r.setAttribute("x", px(b.hand[0] - bx.depth_m / 2));
    r.setAttribute("y", py(bottom + bx.height_m));
    r.setAttribute("width", Math.max(bx.depth_m * PX_PER_M, 2));
    r.setAttribute("height", Math.max(bx.height_m * PX_PER_M, 2));
    const [gh, gv] = m.grf_n[i];
    const zmp = m.zmp_m[i];
    const scale = 0.6 / m.body_weight_n; // 0.6 m per body weight
    const arrow = $("grf-arrow");
    arrow.setAttribute("x1", px(zmp));
    arrow.setAttribute("y1", py(0));
    arrow.setAttribute("x2", px(zmp + gh * scale));
    arrow.setAttribute("y2", py(gv * scale));
    const dot = $("zmp-dot");
    dot.setAttribute("cx", px(zmp));
    dot.setAttribute("cy", py(0));
    dot.setAttribute("r", 4);
    const g = $("anim");
    g.dataset.frame = String(i);
    $("scrub").value = String(i);
    $("anim-time").textContent = `t = ${fmt(m.t[i], 2)} s, GRF ${fmt(gv, 0)} N, ZMP ${fmt(zmp, 3)} m`;
    for (const c of document.querySelectorAll(".cursor")) {
      const x = Number(c.dataset.x0) + (Number(c.dataset.w) * m.t[i]) / m.t[m.t.length - 1];
      c.setAttribute("x1", x);
      c.setAttribute("x2", x);
    }
  }

  const FRAME_MS = 40;
  // One frame step of the animation (a timer, not requestAnimationFrame, so that it also runs
  // under headless Chromium's virtual time).
  function tick() {
    if (!anim.motion || !anim.playing) return;
    anim.frame = (anim.frame + 1) % anim.motion.t.length;
    anim.advanced += 1;
    $("anim").dataset.framesAdvanced = String(anim.advanced);
    drawFrame(anim.frame);
  }

  function showMotion(m, pred, ctx) {
    anim.motion = m;
    anim.stature = JSON.parse(ctx.task).subject.stature_m;
    anim.frame = 0;
    anim.active = pred.active_limits || [];
    const g = $("anim");
    g.classList.remove("hidden");
    g.dataset.frameCount = String(m.t.length);
    g.dataset.for = ctx.task;
    g.dataset.playing = anim.playing ? "1" : "0";
    const f = m.foot_support_m;
    const fsr = $("fsr");
    fsr.setAttribute("x1", px(f[0]));
    fsr.setAttribute("x2", px(f[1]));
    fsr.setAttribute("y1", py(0));
    fsr.setAttribute("y2", py(0));
    $("scrub").max = String(m.t.length - 1);
    drawPlots(m, ctx);
    anim.advanced = 0;
    g.dataset.framesAdvanced = "0";
    drawFrame(0);
    clearInterval(anim.timer);
    anim.timer = setInterval(tick, FRAME_MS);
  }

  // A small time plot: `lines` of {y: [...], cls}, optional shaded spans [t0, t1].
  function timePlot(parent, title, t, lines, spans, unit) {
    const W = 260;
    const H = 130;
    const L = 44;
    const R = 8;
    const T = 18;
    const B = 22;
    const svg = el("svg", { viewBox: `0 0 ${W} ${H}`, class: "plot", role: "img", "aria-label": title }, parent);
    let lo = Infinity;
    let hi = -Infinity;
    for (const l of lines) for (const v of l.y) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!Number.isFinite(lo)) { lo = -1; hi = 1; }
    if (hi - lo < 1e-9) { hi += 1; lo -= 1; }
    const pad = 0.06 * (hi - lo);
    lo -= pad;
    hi += pad;
    const t1 = t[t.length - 1] || 1;
    const X = (s) => L + (W - L - R) * s / t1;
    const Y = (v) => T + (H - T - B) * (hi - v) / (hi - lo);
    el("text", { x: L, y: 12, class: "plot-title" }, svg).textContent = title;
    for (const [a, b] of spans) el("rect", { x: X(a), y: T, width: Math.max(X(b) - X(a), 1), height: H - T - B, class: "span" }, svg);
    el("rect", { x: L, y: T, width: W - L - R, height: H - T - B, class: "frame" }, svg);
    if (lo < 0 && hi > 0) el("line", { x1: L, x2: W - R, y1: Y(0), y2: Y(0), class: "zero" }, svg);
    for (const v of [lo + pad, hi - pad]) el("text", { x: L - 3, y: Y(v) + 3, class: "tick", "text-anchor": "end" }, svg).textContent = fmt(v, Math.abs(v) < 10 ? 2 : 0);
    el("text", { x: W - R, y: H - 6, class: "tick", "text-anchor": "end" }, svg).textContent = fmt(t1, 2) + " s";
    el("text", { x: 2, y: T + 8, class: "tick" }, svg).textContent = unit;
    for (const l of lines) {
      const p = [];
      l.y.forEach((v, i) => { if (Number.isFinite(v)) p.push(X(t[i]).toFixed(1) + "," + Y(v).toFixed(1)); });
      el("polyline", { points: p.join(" "), class: "line " + l.cls }, svg);
    }
    el("line", { x1: L, x2: L, y1: T, y2: H - B, class: "cursor", "data-x0": L, "data-w": W - L - R }, svg);
    return svg;
  }

  function drawPlots(m, ctx) {
    const tp = $("torque-plots");
    tp.textContent = "";
    tp.dataset.for = ctx.task;
    for (const j of m.joints) {
      const lines = [
        { y: j.lower_n_m, cls: "limit" },
        { y: j.upper_n_m, cls: "limit" },
        { y: j.torque_n_m, cls: "torque" },
      ];
      if (j.static_lower_n_m) lines.unshift({ y: j.static_lower_n_m, cls: "static" }, { y: j.static_upper_n_m, cls: "static" });
      const spans = anim.active.filter((a) => a.joint === j.joint).map((a) => [a.start_s, a.end_s]);
      timePlot(tp, `${j.joint} (+ ${j.positive})`, m.t, lines, spans, "N·m").dataset.joint = j.joint;
    }
    const gp = $("grf-plots");
    gp.textContent = "";
    timePlot(gp, "ground reaction: vertical (black), horizontal (red)", m.t,
      [{ y: m.grf_n.map((g) => g[0]), cls: "grf-h" }, { y: m.grf_n.map((g) => g[1]), cls: "torque" }], [], "N");
    const f = m.foot_support_m;
    timePlot(gp, "ZMP (black) within the foot support (green)", m.t,
      [{ y: m.t.map(() => f[0]), cls: "fsr-line" }, { y: m.t.map(() => f[1]), cls: "fsr-line" }, { y: m.zmp_m, cls: "torque" }], [], "m");
  }

  // ---- downloads ----------------------------------------------------------------------
  function saveBlob(blob, name) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.appendChild(a);
    a.click();
    setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
  }

  function fileName(disposition, fallback) {
    const m = /filename="([^"]+)"/.exec(disposition || "");
    return m ? m[1] : fallback;
  }

  async function download(path, fallback) {
    const t = screenTask();
    const s = $("dl-status");
    if (t.error) { s.textContent = t.error; return; }
    s.textContent = `preparing ${fallback}…`;
    try {
      const ctl = new AbortController();
      const r = await post(path, { task: t.task }, { raw: true, signal: ctl.signal });
      saveBlob(r.blob, fileName(r.name, fallback));
      s.textContent = `${fileName(r.name, fallback)} (${fmt(r.ms / 1000, 1)} s)`;
    } catch (e) {
      s.textContent = e.message;
    }
  }

  function downloadJson() {
    const s = $("dl-status");
    if (!state.answers) { s.textContent = "the answers for these inputs are not all in yet"; return; }
    saveBlob(new Blob([JSON.stringify(state.answers, null, 2) + "\n"], { type: "application/json" }), "page-answers.json");
    s.textContent = "page-answers.json";
  }

  // ---- a measured trial -------------------------------------------------------------------
  async function analyseTrial() {
    const s = $("trial-status");
    const out = $("trial-result");
    const file = $("trial-file").files[0];
    out.textContent = "";
    if (!file) { s.textContent = "choose a marker file first"; return; }
    let format = $("trial-format").value;
    if (!format) {
      const ext = file.name.toLowerCase().split(".").pop();
      format = { c3d: "c3d", trc: "trc", csv: "motive-csv" }[ext];
      if (!format) { s.textContent = `cannot tell the format of ${file.name}; choose it`; return; }
    }
    const q = new URLSearchParams({ format, name: file.name, mass_kg: $("trial-mass").value, box_weight_n: $("trial-box").value });
    if ($("trial-stature").value !== "") q.set("stature_m", $("trial-stature").value);
    // Plates as `dynlift analyze --plates` takes them: the C3D trial's own, then each plate
    // file appended to the body after the trial, in order (docs/API.md).
    if ($("trial-own-plates").checked) q.append("plate", "trial");
    const plates = Array.from($("trial-plates").files);
    for (const p of plates) q.append("plate", `${p.size}:${p.name}`);
    const body = plates.length ? new Blob([file].concat(plates)) : file;
    s.textContent = `analysing ${file.name}${plates.length ? ` with ${plates.length} plate file(s)` : ""}…`;
    try {
      for (let attempt = 0; ; attempt++) {
        const r = await fetch("/api/analyze?" + q.toString(), { method: "POST", headers: { "content-type": "application/octet-stream" }, body });
        if (r.status === 503 && attempt < 50) { await new Promise((ok) => setTimeout(ok, 300)); continue; }
        const j = await r.json();
        if (!r.ok) { s.textContent = j.error || r.statusText; return; }
        showTrial(out, j);
        s.textContent = `${j.source}: ${j.frames} frames at ${fmt(j.rate_hz, 0)} Hz; stature ${fmt(j.stature_m, 3)} m (${j.stature_source}); ${j.lifts_found.length} lift(s) found`;
        return;
      }
    } catch (e) {
      s.textContent = e.message;
    }
  }

  // The plate comparison's lag (s, signed); null where no shift has a correlation (the CLI
  // says "lag undefined").
  const lagText = (lag) => (lag === null || lag === undefined || !Number.isFinite(Number(lag))
    ? "undefined" : `${lag >= 0 ? "+" : ""}${Number(lag).toFixed(3)} s`);

  function showTrial(out, j) {
    out.dataset.reps = String(j.repetitions.length);
    table(out, "Each repetition: the measured lift's required strength", ["rep", "from, s", "to, s", "required z", "percentile", "limiting joint", "interval, s"],
      j.repetitions.map((r) => [String(r.rep), fmt(r.analysis.start_s, 2), fmt(r.analysis.end_s, 2), fmt(r.analysis.z, 3),
        fmt(r.analysis.percentile, 1) + " %", r.analysis.limiting_joint,
        `${fmt(r.analysis.limiting_interval_s[0], 2)}–${fmt(r.analysis.limiting_interval_s[1], 2)}`]));
    const withPlates = j.repetitions.filter((r) => r.analysis.plates);
    if (withPlates.length) {
      // The CLI's plate line of each repetition, and the measured against the model's vertical
      // ground reaction over the lift.
      const t = table(out, "Force plates: the measured ground reaction against the model's (from the measured motion)",
        ["rep", "frames", "vertical GRF RMS error", "r (vertical)", "horizontal RMS error", "r (horizontal)", "CoP − ZMP RMS", "lag"],
        withPlates.map((r) => {
          const p = r.analysis.plates;
          return [String(r.rep), String(p.frames),
            `${fmt(p.rms_vertical_n, 1)} N (${fmt(p.rms_vertical_pct_bw, 1)} % BW, ${fmt(p.rms_vertical_pct_of_measured, 1)} % of measured)`,
            fmt(p.correlation_vertical, 3), `${fmt(p.rms_horizontal_n, 1)} N (${fmt(p.rms_horizontal_pct_bw, 1)} % BW)`,
            fmt(p.correlation_horizontal, 3), `${fmt(p.rms_cop_zmp_m, 3)} m`, lagText(p.lag_s)];
        }));
      t.id = "trial-plates-table";
      const plots = html("div", null, out);
      plots.id = "trial-plate-plots";
      for (const r of withPlates) {
        const a = r.analysis;
        const t0 = a.times_s[0];
        const num = (v) => (v === null || v === undefined ? NaN : v);
        timePlot(plots, `rep ${r.rep}: vertical GRF, measured (red) and model (black)`, a.times_s.map((x) => x - t0),
          [{ y: a.plates.measured_grf_n.map((g) => num(g[1])), cls: "grf-h" }, { y: a.grf_n.map((g) => g[1]), cls: "torque" }], [], "N")
          .querySelector(".cursor").remove(); // no animation time here
      }
    }
    out.dataset.plates = String(withPlates.length);
    for (const w of j.warnings) html("p", "warning: " + w, out, "warning");
  }

  function init() {
    drawGrid();
    for (const id of FIELDS) $(id).addEventListener("input", changed);
    makeDraggable("box-start", "s");
    makeDraggable("box-end", "e");
    $("play").addEventListener("click", () => {
      anim.playing = !anim.playing;
      $("play").textContent = anim.playing ? "pause" : "play";
      $("anim").dataset.playing = anim.playing ? "1" : "0";
    });
    $("scrub").addEventListener("input", () => {
      anim.playing = false;
      $("play").textContent = "play";
      $("anim").dataset.playing = "0";
      anim.frame = Number($("scrub").value);
      drawFrame(anim.frame);
    });
    $("dl-toml").addEventListener("click", () => download("/api/task-toml", "page.toml"));
    $("dl-report").addEventListener("click", () => download("/api/report", "page-report.html"));
    $("dl-json").addEventListener("click", downloadJson);
    $("trial-go").addEventListener("click", analyseTrial);
    // The button is disabled in the HTML until its handler is attached: a click before this
    // script has run would otherwise do nothing at all. `data-ready` says the page is live.
    $("trial-go").disabled = false;
    document.documentElement.dataset.ready = "1";
    changed();
  }

  document.addEventListener("DOMContentLoaded", init);
})();
