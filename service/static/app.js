// The page at /: one contact through POST /v1/wear, and attrition over N impacts.
// Every number shown comes from the service; this file only formats and draws.
"use strict";

(function () {
  const NUMBERS = [
    "normalForce", "slidingDistance", "impactSpeed", "attritionSoFar",
    "density", "diameter", "abrasiveWearSeverity", "erosiveWearSeverity",
  ];
  // (switch, the property it needs): the property is sent whenever it is filled in,
  // so that the service, not the page, decides what a switch requires
  const LIMITS = [
    ["useVelocityLimit", "velocityLimit"],
    ["useForceLimit", "forceLimit"],
    ["useAttritionLimit", "attritionLimit"],
  ];
  const FIELDS = NUMBERS.concat(...LIMITS);
  const MAX_IMPACTS = 200;
  const SVG = "http://www.w3.org/2000/svg";

  const $ = (id) => document.getElementById(id);

  function setState(state, message) {
    document.body.dataset.state = state;
    if (message !== undefined) $("status").textContent = message;
  }

  // A number when the text is one; otherwise the text itself, so that the 422 names the
  // field and the reason. Empty: left out (the service then reports a missing field).
  function readValue(id) {
    const text = $(id).value.trim();
    if (text === "") return undefined;
    const x = Number(text);
    return Number.isFinite(x) ? x : text;
  }

  function contactBody() {
    const body = {};
    for (const id of NUMBERS) {
      const v = readValue(id);
      if (v !== undefined) body[id] = v;
    }
    for (const [key, prop] of LIMITS) {
      body[key] = $(key).checked ? "on" : "off";
      const v = readValue(prop);
      if (v !== undefined) body[prop] = v;
    }
    return body;
  }

  // N is the page's own control, not a service field, so the page checks it
  function impactsWanted() {
    const n = Number($("impacts").value);
    if (!Number.isInteger(n) || n < 1 || n > MAX_IMPACTS) {
      showFieldError("impacts", `impacts must be a whole number from 1 to ${MAX_IMPACTS}`);
      return null;
    }
    return n;
  }

  // POST a JSON body; the answer's status and its JSON (null if it is not JSON: only
  // the status is shown then). Shared with impact.js (loaded after this file).
  async function postJson(url, body) {
    const response = await fetch(url, {
      method: "POST",
      headers: { "content-type": "application/json", accept: "application/json" },
      body: JSON.stringify(body),
    });
    let data = null;
    try {
      data = await response.json();
    } catch (_err) {
      data = null;
    }
    return { ok: response.ok, status: response.status, data };
  }
  window.attritionPage = { postJson };

  function postWear(body) {
    return postJson("/v1/wear", body);
  }

  function clearErrors() {
    for (const id of FIELDS.concat(["impacts"])) {
      $(id + "-error").textContent = "";
      $(id).removeAttribute("aria-invalid");
    }
    const list = $("error-list");
    list.replaceChildren();
    list.hidden = true;
  }

  function showFieldError(id, message) {
    const slot = $(id + "-error");
    slot.textContent = slot.textContent ? `${slot.textContent}; ${message}` : message;
    $(id).setAttribute("aria-invalid", "true");
  }

  function listError(field, message) {
    const item = document.createElement("li");
    item.textContent = field ? `${field}: ${message}` : message;
    $("error-list").append(item);
    $("error-list").hidden = false;
  }

  // a 422 carries [{field, msg}, ...]; anything else is shown by status and detail
  function showFailure(reply, when) {
    const prefix = when ? `${when}: ` : "";
    const detail = reply.data && reply.data.detail;
    if (reply.status === 422 && Array.isArray(detail)) {
      for (const d of detail) {
        const field = String(d.field || "");
        const base = field.split(/[.[]/)[0];
        if (FIELDS.includes(base)) showFieldError(base, d.msg);
        listError(field, d.msg);
      }
      setState("error", `${prefix}the service refused the contact (422)`);
    } else {
      const why = typeof detail === "string" ? `: ${detail}` : "";
      setState("error", `${prefix}the service answered ${reply.status}${why}`);
    }
  }

  function clearResult() {
    for (const id of ["xi_erosive", "xi_abrasive", "attrition", "limits"]) {
      $(id).textContent = "–";
    }
  }

  // String(x) is the shortest text that reads back as the same double
  function showResult(r) {
    $("xi_erosive").textContent = String(r.xi_erosive);
    $("xi_abrasive").textContent = String(r.xi_abrasive);
    $("attrition").textContent = String(r.attrition);
    const acted = ["velocity", "force", "attrition"].filter((k) => r.limits[k]);
    $("limits").textContent = acted.length ? acted.join(", ") : "none";
  }

  function niceStep(range, count) {
    const raw = range / count;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const norm = raw / mag;
    return (norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10) * mag;
  }

  function svg(name, attrs, text) {
    const el = document.createElementNS(SVG, name);
    for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
    if (text !== undefined) el.textContent = text;
    return el;
  }

  function clearPlot() {
    $("plot").replaceChildren();
    $("plot-table").tBodies[0].replaceChildren();
  }

  // attrition (fraction of the initial volume) against the impact number 1..N
  function drawPlot(series) {
    clearPlot();
    const plot = $("plot");
    const W = 640, H = 360, left = 90, right = 20, top = 20, bottom = 55;
    const n = series.length;
    const peak = Math.max(...series);
    const yStep = niceStep(peak > 0 ? peak : 1, 5);
    const yTop = Math.max(yStep, Math.ceil(peak / yStep) * yStep);
    const x = (k) => (n === 1 ? (left + W - right) / 2
                              : left + ((k - 1) / (n - 1)) * (W - left - right));
    const y = (v) => H - bottom - (v / yTop) * (H - top - bottom);

    const axes = svg("g", { class: "axes" });
    axes.append(svg("line", { x1: left, y1: H - bottom, x2: W - right, y2: H - bottom }));
    axes.append(svg("line", { x1: left, y1: top, x2: left, y2: H - bottom }));
    for (let i = 0; i * yStep <= yTop * (1 + 1e-9); i++) {
      const v = i * yStep;
      axes.append(svg("line", { x1: left - 5, y1: y(v), x2: left, y2: y(v) }));
      axes.append(svg("text", { x: left - 8, y: y(v) + 4, class: "tick y" },
                      String(Number(v.toPrecision(3)))));
    }
    const xStep = Math.max(1, Math.round(niceStep(Math.max(n - 1, 1), 5)));
    for (let k = 1; k <= n; k += k === 1 && xStep > 1 ? xStep - 1 : xStep) {
      axes.append(svg("line", { x1: x(k), y1: H - bottom, x2: x(k), y2: H - bottom + 5 }));
      axes.append(svg("text", { x: x(k), y: H - bottom + 18, class: "tick x" }, String(k)));
    }
    axes.append(svg("text", { id: "plot-xlabel", x: (left + W - right) / 2, y: H - 12,
                              class: "label x" }, "impact number"));
    axes.append(svg("text", { id: "plot-ylabel", x: 16, y: (top + H - bottom) / 2,
                              class: "label y",
                              transform: `rotate(-90 16 ${(top + H - bottom) / 2})` },
                    "attrition (fraction of initial volume)"));
    plot.append(axes);

    const points = series.map((v, i) => `${x(i + 1)},${y(v)}`).join(" ");
    plot.append(svg("polyline", { id: "plot-line", points }));
    const dots = svg("g", { class: "points" });
    const rows = $("plot-table").tBodies[0];
    series.forEach((v, i) => {
      const dot = svg("circle", { class: "point", cx: x(i + 1), cy: y(v), r: 2.5,
                                  "data-impact": i + 1, "data-attrition": String(v) });
      dot.append(svg("title", {}, `impact ${i + 1}: ${v}`));
      dots.append(dot);
      const row = rows.insertRow();
      row.insertCell().textContent = String(i + 1);
      row.insertCell().textContent = String(v);
    });
    plot.append(dots);
  }

  // Impact k is a POST /v1/wear with attritionSoFar = the attrition after impact k-1.
  // One /v1/wear/batch call would not do: its contacts are independent, each starting
  // from the same attritionSoFar, so a cap reached part-way would not carry over.
  async function compute(event) {
    event.preventDefault();
    clearErrors();
    clearResult();
    clearPlot();
    const n = impactsWanted();
    if (n === null) {
      setState("error", "check the number of impacts");
      return;
    }
    const body = contactBody();
    const button = $("compute");
    button.disabled = true;
    setState("busy", "computing…");
    try {
      const first = await postWear(body);
      if (!first.ok) {
        showFailure(first);
        return;
      }
      showResult(first.data);
      const series = [first.data.attrition];
      for (let k = 2; k <= n; k++) {
        $("status").textContent = `impact ${k} of ${n}…`;
        const next = await postWear({ ...body, attritionSoFar: series[k - 2] });
        if (!next.ok) {
          drawPlot(series);
          showFailure(next, `impact ${k}`);
          return;
        }
        series.push(next.data.attrition);
      }
      drawPlot(series);
      setState("done", `done: ${n} impact${n === 1 ? "" : "s"}`);
    } catch (err) {
      setState("error", `no answer from the service (${err})`);
    } finally {
      button.disabled = false;
    }
  }

  document.addEventListener("DOMContentLoaded", () => {
    $("contact-form").addEventListener("submit", compute);
    setState("ready");
  });
})();
