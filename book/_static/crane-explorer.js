/* The surrogate in the page: evaluates a cranelib surrogate exported by
 * cranelib.surrogate.browser.browser_json (format "cranelib-surrogate-browser", version 1) and redraws its
 * predicted curve as the reader changes the inputs. Plain JavaScript: no kernel, no server, no library.
 * Loaded on every page of the book; it acts only where a <div class="crane-explorer"> names its model
 * (data-model = the id of a <script type="application/json"> holding the JSON). */
(function () {
  "use strict";

  // ------------------------------------------------------------------ the model (the library's predict)
  function sigmoid(v) {  // 1 / (1 + exp(-v)) without overflow, as cranelib.nn.network does it
    if (v >= 0) return 1 / (1 + Math.exp(-v));
    const e = Math.exp(v);
    return e / (1 + e);
  }

  /** The predicted curve (Float64Array of nt) for inputs x (numbers, physical units). */
  function predict(model, x) {
    const net = model.network, act = net.activation === "tanh" ? Math.tanh : sigmoid;
    let z = x.map((v, j) => (v - net.x_shift[j]) / net.x_scale[j]);
    const last = net.layers.length - 1;
    net.layers.forEach((layer, k) => {
      z = layer.W.map((row, i) => {
        let s = 0;
        for (let j = 0; j < row.length; j++) s += row[j] * z[j];
        s += layer.b[i];
        return k < last ? act(s) : s;
      });
    });
    const curve = Float64Array.from(model.mean);
    for (let i = 0; i < model.p; i++) {
      const eta = z[i] * net.y_scale[i] + net.y_shift[i], phi = model.basis[i];
      for (let k = 0; k < curve.length; k++) curve[k] += eta * phi[k];
    }
    return curve;
  }

  /** Names of the inputs outside the training range (the library's ExtrapolationWarning). */
  function outside(model, x) {
    return model.inputs.filter((inp, j) => x[j] < inp.min || x[j] > inp.max).map(inp => inp.name);
  }

  function times(model) {
    const t = model.t;
    if (Array.isArray(t)) return Float64Array.from(t);
    const out = new Float64Array(t.n);
    for (let k = 0; k < t.n; k++) out[k] = t.start + k * t.step;
    return out;
  }

  // ------------------------------------------------------------------ number formatting
  function fmt(v, digits) {
    if (v === 0) return "0";
    const a = Math.abs(v);
    if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1).replace("e+", "e");
    return Number(v.toPrecision(digits)).toString();
  }

  function niceStep(span, n) {
    const raw = span / n, p = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / p;
    return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * p;
  }

  // ------------------------------------------------------------------ the page
  const SVG = "http://www.w3.org/2000/svg";
  const M = {l: 54, r: 10, t: 10, b: 38};

  function el(tag, attrs, parent, ns) {
    const e = ns ? document.createElementNS(SVG, tag) : document.createElement(tag);
    Object.entries(attrs || {}).forEach(([k, v]) => e.setAttribute(k, v));
    if (parent) parent.appendChild(e);
    return e;
  }

  function mount(root) {
    const script = document.getElementById(root.dataset.model);
    if (!script) { root.textContent = "The explorer's model is missing from this page."; return null; }
    const model = JSON.parse(script.textContent);
    if (model.format !== "cranelib-surrogate-browser" || model.version !== 1) {
      root.textContent = "The explorer cannot read this model (format " + model.format + " " + model.version + ").";
      return null;
    }
    const t = times(model), scale = model.curve_unit === "m" ? 1e3 : 1;  // plotted in mm
    const unit = model.curve_unit === "m" ? "mm" : (model.curve_unit || "");
    // one drawing unit = one pixel of the page at mounting (12 px labels on a phone as on a desktop)
    const W = Math.round(Math.max(300, Math.min(640, root.clientWidth || 640))), H = Math.round(Math.min(340, 0.62 * W));
    root.textContent = "";
    // the curve first, the inputs below it
    const view = el("div", {class: "ce-view"}, root);
    const status = el("p", {class: "ce-status", role: "status", "aria-live": "polite"}, view);
    const svg = el("svg", {viewBox: "0 0 " + W + " " + H, class: "ce-plot", role: "img",
                           "aria-label": "predicted midspan deflection against time"}, view, true);
    const axes = el("g", {}, svg, true);
    const meanPath = el("path", {class: "ce-mean", fill: "none"}, svg, true);
    const path = el("path", {class: "ce-curve", fill: "none"}, svg, true);
    const legend = el("p", {class: "ce-legend"}, view);
    legend.innerHTML = '<span class="ce-key ce-key-curve"></span> predicted for these inputs &nbsp; ' +
                       '<span class="ce-key ce-key-mean"></span> mean of the training curves';
    const form = el("div", {class: "ce-inputs"}, root);
    const fields = model.inputs.map((inp, j) => {
      const box = el("div", {class: "ce-field"}, form);
      const id = root.id + "-x" + j;
      const label = el("label", {for: id}, box);
      label.innerHTML = "<b>" + inp.name.replace(/_(\w+)/, "<sub>$1</sub>") + "</b> (" + (inp.unit || "") + ")";
      // the slider reaches a quarter of the training range beyond it on each side (never to zero)
      const pad = (inp.max - inp.min) / 4, lo = Math.max(inp.min - pad, inp.min / 2), hi = inp.max + pad;
      const slider = el("input", {type: "range", min: lo, max: hi, step: (hi - lo) / 1000, value: inp.default,
                                  "aria-label": inp.name + " slider"}, box);
      const number = el("input", {type: "number", id, step: "any", value: inp.default, inputmode: "decimal"}, box);
      const range = el("div", {class: "ce-range"}, box);
      range.textContent = "trained on " + fmt(inp.min, 3) + " – " + fmt(inp.max, 3);
      slider.addEventListener("input", () => { number.value = slider.value; update(); });
      number.addEventListener("input", () => { if (isFinite(parseFloat(number.value))) slider.value = number.value; update(); });
      return {box, slider, number, inp};
    });
    const save = el("button", {type: "button", class: "ce-save"}, root);
    save.textContent = "Download this model (JSON, " + Math.round(script.textContent.length / 1000) + " kB)";
    save.addEventListener("click", () => {  // the very text the page runs, from the page itself
      const a = el("a", {href: URL.createObjectURL(new Blob([script.textContent], {type: "application/json"})),
                         download: "crane-surrogate.json"});
      a.click();
      setTimeout(() => URL.revokeObjectURL(a.href), 1000);
    });

    // y range: the curves at the corners of the training box and at the start, widened if a curve leaves it
    let ymin = Infinity, ymax = -Infinity;
    function cover(c) {
      for (let k = 0; k < c.length; k++) { const v = c[k] * scale; if (v < ymin) ymin = v; if (v > ymax) ymax = v; }
    }
    cover(model.mean);
    for (let c = 0; c < (1 << model.inputs.length); c++)
      cover(predict(model, model.inputs.map((inp, j) => (c >> j) & 1 ? inp.max : inp.min)));
    const tmax = t[t.length - 1], tmin = t[0];
    let drawnRange = null;

    function sx(v) { return M.l + (v - tmin) / (tmax - tmin) * (W - M.l - M.r); }
    function sy(v) { return M.t + (ymax - v) / (ymax - ymin) * (H - M.t - M.b); }

    function drawAxes() {
      axes.textContent = "";
      el("rect", {x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b, class: "ce-frame"}, axes, true);
      const ys = niceStep(ymax - ymin, W < 500 ? 4 : 5);
      for (let v = Math.ceil(ymin / ys) * ys; v <= ymax + 1e-12; v += ys) {
        el("line", {x1: M.l, x2: W - M.r, y1: sy(v), y2: sy(v), class: "ce-grid"}, axes, true);
        el("text", {x: M.l - 6, y: sy(v) + 4, "text-anchor": "end"}, axes, true).textContent = fmt(v, 3);
      }
      const xs = niceStep(tmax - tmin, W < 500 ? 4 : 6);
      for (let v = Math.ceil(tmin / xs) * xs; v <= tmax + 1e-12; v += xs) {
        el("line", {x1: sx(v), x2: sx(v), y1: M.t, y2: H - M.b, class: "ce-grid"}, axes, true);
        el("text", {x: sx(v), y: H - M.b + 16, "text-anchor": "middle"}, axes, true).textContent = fmt(v, 3);
      }
      el("text", {x: (M.l + W - M.r) / 2, y: H - 6, "text-anchor": "middle"}, axes, true).textContent = "time t (s)";
      el("text", {x: 14, y: (M.t + H - M.b) / 2, "text-anchor": "middle",
                  transform: "rotate(-90 14 " + (M.t + H - M.b) / 2 + ")"}, axes, true).textContent =
        "midspan deflection w (" + unit + ")";
      meanPath.setAttribute("d", line(model.mean));
      drawnRange = [ymin, ymax];
    }

    function line(c) {
      let d = "";
      for (let k = 0; k < c.length; k++) d += (k ? "L" : "M") + sx(t[k]).toFixed(1) + " " + sy(c[k] * scale).toFixed(2);
      return d;
    }

    const api = {model, curve: null, x: null, outside: [], lastUpdateMs: NaN, fields, update, root};

    function update() {
      const t0 = performance.now();
      const x = [], bad = [];
      fields.forEach(f => {
        const v = f.number.value.trim() === "" ? NaN : Number(f.number.value);
        f.box.classList.remove("ce-bad", "ce-out");
        if (!isFinite(v) || v <= 0) { bad.push(f.inp.name); f.box.classList.add("ce-bad"); }
        x.push(v);
      });
      if (bad.length) {  // no curve from an invalid input: never a NaN on the screen
        api.curve = null; api.x = null; api.outside = [];
        path.setAttribute("d", "");
        status.className = "ce-status ce-error";
        status.textContent = bad.join(", ") + (bad.length > 1 ? " must be positive numbers" : " must be a positive number") +
                             " (in the units shown); no curve is drawn.";
        api.lastUpdateMs = performance.now() - t0;
        return api;
      }
      const curve = predict(model, x), out = outside(model, x);
      out.forEach(name => fields[model.inputs.findIndex(i => i.name === name)].box.classList.add("ce-out"));
      const before = [ymin, ymax];
      cover(curve);
      if (!drawnRange || before[0] !== ymin || before[1] !== ymax) drawAxes();
      path.setAttribute("d", line(curve));
      let kmax = 0;
      for (let k = 1; k < curve.length; k++) if (Math.abs(curve[k]) > Math.abs(curve[kmax])) kmax = k;
      const peak = "Largest deflection " + fmt(curve[kmax] * scale, 3) + " " + unit + " at t = " + fmt(t[kmax], 3) + " s.";
      if (out.length) {
        status.className = "ce-status ce-warning";
        status.textContent = "Outside the training range in " + out.join(", ") + ": the surrogate extrapolates there " +
                             "(the library warns: ExtrapolationWarning), so this curve is not to be trusted. " + peak;
      } else {
        status.className = "ce-status";
        status.textContent = "Inside the training range. " + peak;
      }
      api.curve = curve; api.x = x; api.outside = out;
      api.lastUpdateMs = performance.now() - t0;
      return api;
    }

    drawAxes();
    update();
    return api;
  }

  const CraneExplorer = {predict, outside, mount, instances: []};
  window.CraneExplorer = CraneExplorer;
  function start() {
    document.querySelectorAll(".crane-explorer[data-model]").forEach(root => {
      const api = mount(root);
      if (api) CraneExplorer.instances.push(api);
    });
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
