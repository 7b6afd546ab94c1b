// The page's impact view: one impact through POST /v1/simulate (normal force, overlap
// and attrition of sphere 1 against time) and a wear map over speed and angle through
// POST /v1/sweep. The page builds the case and picks its time step; every number shown
// comes from the service. Units: SI, angles in degrees.
"use strict";

(function () {
  const SVG = "http://www.w3.org/2000/svg";
  // the time step is a 200th of the shortest Hertz contact; a contact then spans some
  // 200 steps, enough for smooth curves and within the sweep's step limits
  const STEPS_PER_CONTACT = 200;
  // samples of the time series, about (rows: samples x bodies, far below sim_max_rows)
  const SAMPLES = 300;
  // the start gap between the surfaces, along the path, as a fraction of sphere 1's
  // diameter: small, so that two spheres meet at nearly the angle set at the start
  const GAP = 0.005;
  // an elastic Hertz impact lasts 2 I delta_max / v, I = 0.4 B(0.4, 0.5) = 1.4716
  // (refmodel.analytic.hertz_contact_time); damping lengthens it a little: MARGIN
  const HERTZ_INTEGRAL = 1.4716;
  const MARGIN = 1.6;

  const BODY = ["youngsModulus", "poissonsRatio", "density", "diameter"];
  const PAIR = [
    "coefficientRestitution", "coefficientFriction",
    "abrasiveWearSeverity", "erosiveWearSeverity",
  ];
  const MAP = [
    "map-speed-from", "map-speed-to", "map-speed-count",
    "map-angle-from", "map-angle-to", "map-angle-count",
  ];
  const INPUTS = [
    ...BODY.map((k) => `impact-${k}-1`), ...BODY.map((k) => `impact-${k}-2`),
    ...PAIR.map((k) => `impact-${k}`), "impact-speed", "impact-angle", ...MAP,
  ];

  const $ = (id) => document.getElementById(id);
  const view = () => $("impact-view");

  function setState(state, message, where) {
    view().dataset.state = state;
    if (message !== undefined) $(where || "impact-status").textContent = message;
  }

  // a number when the text is one; otherwise the text itself, so that the service's
  // 422 names the field and the reason
  function read(id) {
    const text = $(id).value.trim();
    const x = Number(text);
    return text !== "" && Number.isFinite(x) ? x : text;
  }

  const wall = () => $("impact-scene").value === "sphere-wall";

  function showScene() {
    $("impact-body2").textContent = wall() ? "The wall" : "Sphere 2 (at rest)";
    for (const el of document.querySelectorAll("#impact-form .sphere-only")) {
      el.hidden = wall();
    }
  }

  // -- the case ----------------------------------------------------------------------

  function material(k) {
    return { youngsModulus: read(`impact-youngsModulus-${k}`),
             poissonsRatio: read(`impact-poissonsRatio-${k}`) };
  }

  function interaction() {
    const out = {};
    for (const k of PAIR) out[k] = read(`impact-${k}`);
    return out;
  }

  const num = (x, fallback) => (typeof x === "number" && x > 0 ? x : fallback);

  // the Hertz contact duration (s) at normal speed vn (m/s), from the form's numbers;
  // a fallback where one is not a number: the service then names the bad field
  function contactTime(vn) {
    const E1 = num(read("impact-youngsModulus-1"), 1e7), E2 = num(read("impact-youngsModulus-2"), 1e7);
    const nu1 = Number(read("impact-poissonsRatio-1")) || 0.3;
    const nu2 = Number(read("impact-poissonsRatio-2")) || 0.3;
    const d1 = num(read("impact-diameter-1"), 0.01), rho1 = num(read("impact-density-1"), 2500);
    const d2 = num(read("impact-diameter-2"), 0.01), rho2 = num(read("impact-density-2"), 2500);
    const yEff = 1 / ((1 - nu1 * nu1) / E1 + (1 - nu2 * nu2) / E2);
    const m1 = rho1 * Math.PI * d1 ** 3 / 6, m2 = rho2 * Math.PI * d2 ** 3 / 6;
    const mEff = wall() ? m1 : m1 * m2 / (m1 + m2);
    const rEff = wall() ? d1 / 2 : (d1 * d2) / (2 * (d1 + d2));
    const v = Math.max(vn, 1e-3);
    const deltaMax = ((15 * mEff * v * v) / (16 * yEff * Math.sqrt(rEff))) ** 0.4;
    return 2 * HERTZ_INTEGRAL * deltaMax / v;
  }

  // a round time step: 1, 2 or 5 times a power of ten, at most dt
  function roundDown(dt) {
    const mag = 10 ** Math.floor(Math.log10(dt));
    const m = dt / mag;
    // toPrecision: 5 * 1e-7 is 4.9999999999999996e-7 in doubles; the case gets 5e-7
    return Number(((m >= 5 ? 5 : m >= 2 ? 2 : 1) * mag).toPrecision(1));
  }

  // A case in the case format: sphere 1 (type 1) and the wall or sphere 2 (type 2), no
  // gravity. ``start`` places sphere 1 at the gap g from its touch along -v, so it
  // touches at the angle given; velocity (m/s) is its velocity.
  function buildCase(name, position, velocity, timestep, duration, outputEvery) {
    const pair = interaction();
    const d1 = read("impact-diameter-1");
    const sphere1 = { type: 1, diameter: d1, density: read("impact-density-1"),
                      position, velocity };
    const sphere2 = { type: 2, diameter: read("impact-diameter-2"),
                      density: read("impact-density-2"),
                      position: [0, 0, 0], velocity: [0, 0, 0] };
    const c = {
      name,
      description: "built by the page at / (impact view)",
      simulation: { timestep, duration, output_every: outputEvery },
      contact: { normal: "hertz", tangential: "history/attrition",
                 settings: { outputAttritionSeparate: "on" } },
      materials: { 1: material(1), 2: material(2) },
      // one contact, of 1 and 2; the same-type pairs never touch here
      interactions: { "1-1": pair, "1-2": pair, "2-2": pair },
      particles: wall() ? [sphere1] : [sphere1, sphere2],
    };
    if (wall()) c.walls = [{ type: 2, plane: "zplane", offset: 0 }];
    return c;
  }

  // where sphere 1 touches body 2 on its +z side (m): centre height at the touch
  function touchHeight() {
    const r1 = num(read("impact-diameter-1"), 0.01) / 2;
    return wall() ? r1 : r1 + num(read("impact-diameter-2"), 0.01) / 2;
  }

  function impactCase() {
    const speed = read("impact-speed"), angle = read("impact-angle"); // checked numbers
    const theta = (angle * Math.PI) / 180;
    const dir = [Math.sin(theta), 0, -Math.cos(theta)]; // unit, towards the surface
    const g = GAP * num(read("impact-diameter-1"), 0.01);
    const h = touchHeight();
    const position = [-g * dir[0], 0, h - g * dir[2]];
    const velocity = dir.map((c) => speed * c);
    const tc = contactTime(speed * Math.cos(theta));
    const dt = roundDown(tc / STEPS_PER_CONTACT);
    const duration = g / speed + MARGIN * tc;
    const steps = Math.round(duration / dt);
    return buildCase("page_impact", position, velocity, dt, steps * dt,
                     Math.max(1, Math.round(steps / SAMPLES)));
  }

  // -- errors ------------------------------------------------------------------------

  // the form's input a 422's field path names, if any
  function inputOf(field) {
    let m = /^case\.materials\.(\d)\.(\w+)/.exec(field);
    if (m) return `impact-${m[2]}-${m[1]}`;
    m = /^case\.particles\[(\d)\]\.(\w+)/.exec(field);
    if (m) return `impact-${m[2]}-${Number(m[1]) + 1}`;
    m = /^case\.interactions\."\d-\d"\.(\w+)/.exec(field);
    if (m) return `impact-${m[1]}`;
    m = /^axes\[(\d)\]/.exec(field);
    if (m) return m[1] === "0" ? "map-speed-count" : "map-angle-count";
    return null;
  }

  function clearErrors() {
    for (const id of INPUTS) {
      $(id + "-error").textContent = "";
      $(id).removeAttribute("aria-invalid");
    }
    $("impact-errors").replaceChildren();
    $("impact-errors").hidden = true;
  }

  function showFailure(reply, where, what) {
    const detail = reply.data && reply.data.detail;
    if (reply.status === 422 && Array.isArray(detail)) {
      for (const d of detail) {
        const id = inputOf(String(d.field || ""));
        if (id && $(id)) {
          const slot = $(id + "-error");
          slot.textContent = slot.textContent ? `${slot.textContent}; ${d.msg}` : d.msg;
          $(id).setAttribute("aria-invalid", "true");
        }
        const item = document.createElement("li");
        item.textContent = `${d.field}: ${d.msg}`;
        $("impact-errors").append(item);
        $("impact-errors").hidden = false;
      }
      setState("error", `the service refused the ${what} (422)`, where);
    } else {
      const why = typeof detail === "string" ? `: ${detail}` : "";
      setState("error", `the service answered ${reply.status}${why}`, where);
    }
  }

  // app.js (loaded first) posts for both views
  function post(url, body) {
    return window.attritionPage.postJson(url, body);
  }

  // -- drawing -----------------------------------------------------------------------

  function el(name, attrs, text) {
    const node = document.createElementNS(SVG, name);
    for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
    if (text !== undefined) node.textContent = text;
    return node;
  }

  function niceStep(range, count) {
    const raw = range / count;
    const mag = 10 ** Math.floor(Math.log10(raw));
    const m = raw / mag;
    return (m < 1.5 ? 1 : m < 3 ? 2 : m < 7 ? 5 : 10) * mag;
  }

  const label = (v) => String(Number(v.toPrecision(3)));

  // ys against xs, on axes from 0 (both are >= 0 here, but a damping-dominated normal
  // force at the contact's end may dip below: the y axis then starts below 0)
  function linePlot(id, xs, ys, xlabel, ylabel) {
    const plot = $(id);
    plot.replaceChildren();
    const W = 640, H = 260, left = 80, right = 20, top = 15, bottom = 50;
    const xMax = Math.max(...xs) || 1;
    const yHi = Math.max(...ys), yLo = Math.min(0, ...ys);
    const yStep = niceStep(yHi - yLo || 1, 4);
    const y0 = Math.floor(yLo / yStep) * yStep, y1 = Math.max(yStep, Math.ceil(yHi / yStep) * yStep);
    const xStep = niceStep(xMax, 5);
    const x = (v) => left + (v / xMax) * (W - left - right);
    const y = (v) => H - bottom - ((v - y0) / (y1 - y0)) * (H - top - bottom);
    const axes = el("g", { class: "axes" });
    axes.append(el("line", { x1: left, y1: H - bottom, x2: W - right, y2: H - bottom }));
    axes.append(el("line", { x1: left, y1: top, x2: left, y2: H - bottom }));
    for (let v = y0; v <= y1 * (1 + 1e-9); v += yStep) {
      axes.append(el("line", { x1: left - 5, y1: y(v), x2: left, y2: y(v) }));
      axes.append(el("text", { x: left - 8, y: y(v) + 4, class: "tick y" }, label(v)));
    }
    for (let v = 0; v <= xMax * (1 + 1e-9); v += xStep) {
      axes.append(el("line", { x1: x(v), y1: H - bottom, x2: x(v), y2: H - bottom + 5 }));
      axes.append(el("text", { x: x(v), y: H - bottom + 18, class: "tick x" }, label(v)));
    }
    axes.append(el("text", { x: (left + W - right) / 2, y: H - 10, class: "label x" }, xlabel));
    const mid = (top + H - bottom) / 2;
    axes.append(el("text", { x: 14, y: mid, class: "label y",
                             transform: `rotate(-90 14 ${mid})` }, ylabel));
    plot.append(axes);
    const points = xs.map((v, i) => `${x(v).toFixed(2)},${y(ys[i]).toFixed(2)}`).join(" ");
    plot.append(el("polyline", { class: "line", points, "data-count": xs.length }));
  }

  // a perceptually even dark-to-light scale (viridis' end points and three between)
  const STOPS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];

  function colour(t) {
    const s = Math.min(Math.max(t, 0), 1) * (STOPS.length - 1);
    const k = Math.min(Math.floor(s), STOPS.length - 2), f = s - k;
    const c = STOPS[k].map((a, i) => Math.round(a + f * (STOPS[k + 1][i] - a)));
    return `rgb(${c[0]},${c[1]},${c[2]})`;
  }

  // one cell a member, speed along x and angle up y, in the axes' value order
  function wearMap(speeds, angles, columns) {
    const map = $("wear-map");
    map.replaceChildren();
    const W = 640, H = 420, left = 70, right = 130, top = 15, bottom = 55;
    const nx = speeds.length, ny = angles.length;
    const cw = (W - left - right) / nx, ch = (H - top - bottom) / ny;
    const values = columns["attrition_1"].filter((v) => v !== null);
    const lo = Math.min(...values), hi = Math.max(...values);
    const scale = (v) => (hi > lo ? (v - lo) / (hi - lo) : 0.5);
    const cells = el("g", { class: "cells" });
    columns["member"].forEach((m, k) => {
      const i = speeds.indexOf(columns["impact.speed"][k]);
      const j = angles.indexOf(columns["impact.angle"][k]);
      const v = columns["attrition_1"][k];
      const cell = el("rect", {
        class: "cell", x: left + i * cw, y: H - bottom - (j + 1) * ch, width: cw, height: ch,
        fill: v === null ? "#bbb" : colour(scale(v)),
        "data-member": m, "data-speed": speeds[i], "data-angle": angles[j],
        "data-attrition": v === null ? "" : String(v),
      });
      cell.append(el("title", {}, `speed ${speeds[i]} m/s, angle ${angles[j]}°: ` +
                                  (v === null ? "no value" : `attrition ${v}`)));
      cells.append(cell);
    });
    map.append(cells);
    const axes = el("g", { class: "axes" });
    speeds.forEach((s, i) => axes.append(el("text", { x: left + (i + 0.5) * cw,
      y: H - bottom + 16, class: "tick x" }, label(s))));
    angles.forEach((a, j) => axes.append(el("text", { x: left - 6,
      y: H - bottom - (j + 0.5) * ch + 4, class: "tick y" }, label(a))));
    axes.append(el("text", { id: "wear-map-xlabel", x: left + (W - left - right) / 2, y: H - 15,
                             class: "label x" }, "impact speed (m/s)"));
    const mid = (top + H - bottom) / 2;
    axes.append(el("text", { id: "wear-map-ylabel", x: 16, y: mid, class: "label y",
                             transform: `rotate(-90 16 ${mid})` }, "impact angle (deg)"));
    map.append(axes);
    // the colour scale: 20 bands from the smallest attrition (bottom) to the largest
    const bar = el("g", { id: "wear-map-scale" });
    const bx = W - right + 25, bh = (H - top - bottom) / 20;
    for (let b = 0; b < 20; b++) {
      bar.append(el("rect", { x: bx, y: H - bottom - (b + 1) * bh, width: 18, height: bh + 0.5,
                              fill: colour((b + 0.5) / 20) }));
    }
    bar.append(el("text", { x: bx + 22, y: H - bottom, class: "tick", id: "wear-map-min" },
                  label(lo)));
    bar.append(el("text", { x: bx + 22, y: top + 10, class: "tick", id: "wear-map-max" },
                  label(hi)));
    const barMid = top + (H - top - bottom) / 2;
    bar.append(el("text", { x: bx - 8, y: barMid, class: "label",
                            transform: `rotate(-90 ${bx - 8} ${barMid})` }, "attrition (1)"));
    map.append(bar);
  }

  // -- the two runs ------------------------------------------------------------------

  function clearImpact() {
    for (const id of ["plot-normalForce", "plot-overlap", "plot-attrition"]) $(id).replaceChildren();
    $("impact-table").tBodies[0].replaceChildren();
    for (const k of ["attrition_1", "attrition_erosive_1", "attrition_abrasive_1", "steps"]) {
      $(`impact-${k}`).textContent = "–";
    }
  }

  // speed and angle are the page's own controls (the case holds a velocity), so the
  // page checks them
  function impactWanted() {
    const speed = read("impact-speed"), angle = read("impact-angle");
    let ok = true;
    const refuse = (id, msg) => {
      $(id + "-error").textContent = msg;
      $(id).setAttribute("aria-invalid", "true");
      ok = false;
    };
    if (!(typeof speed === "number" && speed > 0)) refuse("impact-speed", "speed must be a number > 0");
    if (!(typeof angle === "number" && angle >= 0 && angle < 90)) {
      refuse("impact-angle", "angle must be a number from 0 (head-on) to below 90 (grazing)");
    }
    return ok;
  }

  async function runImpact(event) {
    event.preventDefault();
    clearErrors();
    clearImpact();
    if (!impactWanted()) {
      setState("error", "check the speed and the angle");
      return;
    }
    const c = impactCase();
    $("impact-case").textContent = JSON.stringify(c, null, 1);
    setState("busy", "running the impact…");
    $("impact-run").disabled = true;
    try {
      const reply = await post("/v1/simulate", { case: c, timeseries: true, contacts: true });
      if (!reply.ok) {
        showFailure(reply, "impact-status", "case");
        return;
      }
      const body = reply.data, ts = body.timeseries, cols = ts.columns;
      const at = (name) => cols.indexOf(name);
      const rows = ts.rows.filter((r) => r[at("id")] === body.particles[0].id);
      const t = rows.map((r) => r[at("time")]);
      const fn = rows.map((r) => r[at("normalForce")]);
      const overlap = rows.map((r) => r[at("overlap")]);
      const attrition = rows.map((r) => r[at("attrition")]);
      linePlot("plot-normalForce", t, fn, "time (s)", "normal force (N)");
      linePlot("plot-overlap", t, overlap, "time (s)", "overlap (m)");
      linePlot("plot-attrition", t, attrition, "time (s)", "attrition (1)");
      const table = $("impact-table").tBodies[0];
      rows.forEach((_r, k) => {
        const row = table.insertRow();
        for (const v of [t[k], fn[k], overlap[k], attrition[k]]) {
          row.insertCell().textContent = String(v);
        }
      });
      const p = body.particles[0];
      $("impact-attrition_1").textContent = String(p.attrition);
      $("impact-attrition_erosive_1").textContent = String(p.attrition_erosive);
      $("impact-attrition_abrasive_1").textContent = String(p.attrition_abrasive);
      $("impact-steps").textContent = `${body.steps} × ${body.timestep} s`;
      setState("done", `done: ${body.steps} steps in ${body.elapsed_s.toFixed(2)} s`);
    } catch (err) {
      setState("error", `no answer from the service (${err})`);
    } finally {
      $("impact-run").disabled = false;
    }
  }

  // The base case is head-on, sphere 1 the gap g above its touch; the sweep's impact
  // helpers then set its speed and angle in that frame (n = +z, t = +x).
  function mapRequest() {
    const s0 = num(read("map-speed-from"), 1), s1 = num(read("map-speed-to"), 1);
    const a0 = Number(read("map-angle-from")) || 0, a1 = Number(read("map-angle-to")) || 0;
    const slow = Math.min(s0, s1) * Math.cos((Math.max(a0, a1) * Math.PI) / 180);
    const fast = Math.max(s0, s1) * Math.cos((Math.min(a0, a1) * Math.PI) / 180);
    const g = GAP * num(read("impact-diameter-1"), 0.01);
    const tcSlow = contactTime(slow);
    const dt = roundDown(contactTime(fast) / STEPS_PER_CONTACT);
    // the slowest normal approach flies longest and stays longest
    const steps = Math.round((g / Math.max(slow, 1e-3) + MARGIN * tcSlow) / dt);
    const c = buildCase("page_wear_map", [0, 0, touchHeight() + g], [0, 0, -fast], dt,
                        steps * dt, steps);
    const axis = (path, prefix) => ({
      path,
      linspace: [read(`${prefix}-from`), read(`${prefix}-to`), read(`${prefix}-count`)],
    });
    return { case: c, axes: [axis("impact.speed", "map-speed"), axis("impact.angle", "map-angle")] };
  }

  async function runMap() {
    clearErrors();
    $("wear-map").replaceChildren();
    const request = mapRequest();
    $("map-request").textContent = JSON.stringify(request, null, 1);
    setState("busy", "running the sweep…", "map-status");
    $("map-run").disabled = true;
    try {
      const reply = await post("/v1/sweep", request);
      if (!reply.ok) {
        showFailure(reply, "map-status", "sweep");
        return;
      }
      const body = reply.data;
      const [speeds, angles] = body.axes.map((a) => a.values);
      wearMap(speeds, angles, body.columns);
      setState("done", `done: ${body.members} members in ${body.elapsed_s.toFixed(2)} s`,
               "map-status");
    } catch (err) {
      setState("error", `no answer from the service (${err})`, "map-status");
    } finally {
      $("map-run").disabled = false;
    }
  }

  document.addEventListener("DOMContentLoaded", () => {
    $("impact-form").addEventListener("submit", runImpact);
    $("map-run").addEventListener("click", runMap);
    $("impact-scene").addEventListener("change", showScene);
    showScene();
    setState("ready");
  });
})();
