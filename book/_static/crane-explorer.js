/* The surrogate in the page, checked by the solver in the page. Reads a "cranelib-explorer" document (written by
 * cranelib.book.chapters.explorer.page_json): the surrogates exported by cranelib.surrogate.browser.browser_json
 * (format "cranelib-surrogate-browser", version 2) and the crane of cranelib.surrogate.browser.solver_model
 * ("cranelib-solver-browser", version 1). On every change of an input it evaluates each surrogate and simulates
 * the crossing with a port of cranelib's implicit Newmark solver (cranelib.simulate(..., scheme="implicit"),
 * tested equal to 1e-9), draws all the curves and the ensemble's band, and states each surrogate's peak against
 * the solver's. Plain JavaScript: no kernel, no server, no library. Loaded on every page of the book; it acts only
 * where a <div class="crane-explorer"> names its document (data-model = the id of a <script type="application/json">).
 */
(function () {
  "use strict";

  // ------------------------------------------------------------------ the surrogates (the library's predict)
  function sigmoid(v) {  // 1 / (1 + exp(-v)) without overflow, as cranelib.nn.network does it
    if (v >= 0) return 1 / (1 + Math.exp(-v));
    const e = Math.exp(v);
    return e / (1 + e);
  }

  /** An array of the document: {shape, f64} (float64 bytes, little-endian, base64) as Float64Array rows, or as is. */
  function unpack(v) {
    if (Array.isArray(v)) return v;
    const bin = atob(v.f64), view = new DataView(new ArrayBuffer(bin.length));
    for (let i = 0; i < bin.length; i++) view.setUint8(i, bin.charCodeAt(i));
    const n = bin.length / 8, flat = new Float64Array(n);
    for (let i = 0; i < n; i++) flat[i] = view.getFloat64(8 * i, true);
    if (v.shape.length === 1) return flat;
    const cols = v.shape[1];
    return Array.from({length: v.shape[0]}, (_, r) => flat.subarray(r * cols, (r + 1) * cols));
  }

  /** The document's packed arrays (mean, basis) unpacked, once. */
  function prepare(model) {
    if (!model._ready) { model.mean = unpack(model.mean); model.basis = unpack(model.basis); model._ready = true; }
    return model;
  }

  /** The KL coordinates of one network for inputs x. */
  function coordinates(net, x) {
    const act = net.activation === "tanh" ? Math.tanh : sigmoid;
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
    return z.map((v, i) => v * net.y_scale[i] + net.y_shift[i]);
  }

  /** The predicted curve (Float64Array of nt) for inputs x (physical units), and for an ensemble its band
   *  {curve, lo, hi}: Surrogate.predict / Ensemble.predict(return_band=True), step by step. */
  function predict(model, x) {
    prepare(model);
    const nt = model.mean.length, nets = model.networks;
    const s = model.target.name === "static" ? (x[2] + x[3]) * model.target.coefficient / x[0] : null;
    const mean = new Float64Array(nt), m2 = new Float64Array(nt), c = new Float64Array(nt);
    nets.forEach((net, m) => {
      const eta = coordinates(net, x);
      c.set(model.mean);
      for (let i = 0; i < model.p; i++) {
        const e = eta[i], phi = model.basis[i];
        for (let k = 0; k < nt; k++) c[k] += e * phi[k];
      }
      if (s !== null) for (let k = 0; k < nt; k++) c[k] *= s;
      if (m === 0) { mean.set(c); return; }
      for (let k = 0; k < nt; k++) {  // Ensemble.mean_std's running mean and sum of squares
        const d = c[k] - mean[k];
        mean[k] += d / (m + 1);
        m2[k] += d * (c[k] - mean[k]);
      }
    });
    if (!model.band) return {curve: mean, lo: null, hi: null};
    const lo = new Float64Array(nt), hi = new Float64Array(nt), f = model.band.scale * model.band.z;
    for (let k = 0; k < nt; k++) {
      const half = f * Math.sqrt(m2[k] / (nets.length - 1));
      lo[k] = mean[k] - half;
      hi[k] = mean[k] + half;
    }
    return {curve: mean, lo, hi};
  }

  /** Names of the inputs outside a model's training range (the library's ExtrapolationWarning). */
  function outside(model, x) {
    return model.inputs.filter((inp, j) => x[j] < inp.min || x[j] > inp.max).map(inp => inp.name);
  }

  // ------------------------------------------------------------------ the solver (cranelib.simulate, implicit)
  const STATUS = {1: "the state became non-finite (NaN or inf)", 2: "Newton's iteration did not converge",
                  3: "the swing angle left the physical range |theta| < pi/2",
                  4: "the girder deflection grew beyond 1000 times the static deflection"};

  /** What does not depend on the five inputs, computed once: the time grid, the trolley path and the mode shapes
   *  along it (cranelib.physics.simulate._tables), the Newmark constants and the scratch vectors. */
  function solverSetup(sol) {
    const N = sol.n_modes, n = sol.n_steps, nt = n + 1, L = sol.L, dt = sol.dt;
    const t = new Float64Array(nt), stop = n * dt, step = stop / n;  // numpy.linspace(0, n dt, n + 1)
    for (let k = 0; k < nt; k++) t[k] = k * step + 0.0;
    t[n] = stop;
    const kappa = new Float64Array(N);
    for (let i = 0; i < N; i++) kappa[i] = (i + 1) * Math.PI / L;
    const PH = new Float64Array(nt * N), DPH = new Float64Array(nt * N), DDPH = new Float64Array(nt * N);
    for (let k = 0; k < nt; k++) {
      const xc = Math.min(Math.max(sol.x0 + sol.v * t[k], 0.0), L);  // ConstantSpeed, clipped to the girder
      for (let i = 0; i < N; i++) {
        const arg = xc * kappa[i], s = Math.sin(arg), c = Math.cos(arg);
        PH[k * N + i] = s;
        DPH[k * N + i] = kappa[i] * c;
        DDPH[k * N + i] = -(kappa[i] * kappa[i]) * s;
      }
    }
    const phOut = new Float64Array(N), kUnit = new Float64Array(N);
    for (let i = 0; i < N; i++) {
      phOut[i] = Math.sin(sol.x * kappa[i]);
      kUnit[i] = 1.0 * Math.pow(Math.PI, 4) * Math.pow(i + 1, 4) / (2.0 * Math.pow(L, 3));
    }
    const b = sol.beta, g = sol.gamma;
    const a = [1.0 / (b * dt * dt), g / (b * dt), 1.0 / (b * dt), 1.0 / (2.0 * b) - 1.0, g / b - 1.0,
               0.5 * dt * (g / b - 2.0), dt * (1.0 - g), g * dt];
    const vec = () => new Float64Array(N);
    return {sol, N, nt, t, PH, DPH, DDPH, phOut, kUnit, a, xd: sol.v, xdd: 0.0,
            work: {k: vec(), dinv: vec(), q: vec(), dq: vec(), ddq: vec(), A: vec(), B: vec(), H: vec(),
                   r0: vec(), w0: vec(), f0: vec(), m0: vec()}};
  }

  /** Refusals and warnings of simulate's time-step check (cranelib.physics.checks._check_resolution). */
  function resolution(tab, x) {
    const sol = tab.sol, EI = x[0], m_b = x[1], l = x[4];
    const T1 = 2 * Math.PI / (Math.pow(Math.PI / sol.L, 2) * Math.sqrt(EI / m_b)), Tp = 2 * Math.PI * Math.sqrt(l / sol.g);
    const T = Math.min(T1, Tp), which = T1 <= Tp ? "fundamental girder period" : "pendulum period";
    if (sol.dt > T / sol.min_steps_per_period)
      return {refuse: "the " + which + " is " + fmt(T, 4) + " s: dt = " + sol.dt + " s resolves it with fewer than " +
                      sol.min_steps_per_period + " steps, so simulate refuses these inputs"};
    if (sol.dt > T / sol.warn_steps_per_period)
      return {warn: "fewer than " + sol.warn_steps_per_period + " steps per " + which + ": inaccurate"};
    return {};
  }

  /** One crossing for inputs x = [EI, m_b, m_c, m_p, l]: cranelib.physics.newmark's implicit scheme, operation for
   *  operation (_constants, _workspace, _initial_state, _step_implicit, _newton_update, _record).
   *  Returns {w: midspan deflection (nt), theta (nt), status, step, thetaMax}. */
  function simulate(tab, x) {
    const sol = tab.sol, N = tab.N, nt = tab.nt, a = tab.a, PH = tab.PH, DPH = tab.DPH, DDPH = tab.DDPH;
    const W = tab.work, k = W.k, dinv = W.dinv, q = W.q, dq = W.dq, ddq = W.ddq, A = W.A, B = W.B, H = W.H;
    const [EI, m_b, m_c, m_p, l] = x, L = sol.L, g = sol.g, e = 1.0;  // coupling: the moving-mass model
    const [a0, a1, a2, a3, , , a6, a7] = a;
    const hb = 0.5 * m_b * L, mcp = m_c + m_p, mpl = m_p * l, wh = e * mcp, dt = a7 / sol.gamma;
    const limit = sol.deflection_limit * mcp * g * Math.pow(L, 3) / (48.0 * EI);
    const rtol = sol.newton.rtol, atol = sol.newton.atol, maxit = sol.newton.maxit;
    for (let j = 0; j < N; j++) {
      k[j] = EI * tab.kUnit[j];
      dinv[j] = 1.0 / (hb * a0 + k[j]);
      q[j] = 0.0; dq[j] = 0.0; ddq[j] = 0.0;
    }
    const w = new Float64Array(nt), theta = new Float64Array(nt);
    const xd = tab.xd, xdd = tab.xdd;
    // the initial state: the girder at rest, the accelerations from M u''(0) = -(C u' + K u - P)
    let th = sol.theta0, dth = sol.dtheta0, ddth;
    {
      const sn = Math.sin(th), cs = Math.cos(th), wdd = 0.0;  // q = q' = q'' = 0
      const load = e * ((m_c + m_p) * wdd - m_p * l * (0.0 * sn + dth * dth * cs)) - (m_c + m_p) * g;
      const r_th = m_p * l * (l * 0.0 - e * wdd * sn + g * sn + xdd * cs);
      for (let j = 0; j < N; j++) {
        W.r0[j] = -e * mpl * sn * PH[j];
        W.w0[j] = e * mcp * PH[j];
        W.f0[j] = -(hb * 0.0 + k[j] * 0.0 + PH[j] * load);
        W.m0[j] = 1.0 / hb;
      }
      // solve_structured(mpl l, r0, -e mpl sn, m0, PH[0], w0, -r_th, f0, ddq)
      const s_ = mpl * l, c_ = -e * mpl * sn, f_th = -r_th;
      let alpha = 0.0, beta = 0.0;
      for (let j = 0; j < N; j++) {
        alpha += W.w0[j] * PH[j] * W.m0[j];
        beta += W.w0[j] * W.f0[j] * W.m0[j];
      }
      const den = 1.0 + alpha, bd = beta / den;
      let ry0 = 0.0, rz = 0.0;
      for (let j = 0; j < N; j++) {
        const dphi = PH[j] * W.m0[j], y0 = W.f0[j] * W.m0[j] - dphi * bd;
        ddq[j] = y0;
        ry0 += W.r0[j] * y0;
        rz += W.r0[j] * dphi;
      }
      rz /= den;
      ddth = (f_th - ry0) / (s_ - c_ * rz);
      const ct = c_ * ddth / den;
      for (let j = 0; j < N; j++) ddq[j] -= ct * PH[j] * W.m0[j];
    }
    const c1 = 2.0 * a1 * xd + xdd, c2 = xd * xd;
    let thetaMax = 0.0;
    for (let n = 0; n < nt; n++) {
      if (n > 0) {  // _step_implicit
        const o = n * N;
        const A_th = a0 * th + a2 * dth + a3 * ddth, B_th = dth + a6 * ddth;
        th = th + dt * dth + 0.5 * dt * dt * ddth;  // predictor
        let hp = 0.0;
        for (let j = 0; j < N; j++) {
          A[j] = a0 * q[j] + a2 * dq[j] + a3 * ddq[j];
          B[j] = dq[j] + a6 * ddq[j];
          q[j] = q[j] + dt * dq[j] + 0.5 * dt * dt * ddq[j];
          const hj = a0 * PH[o + j] + c1 * DPH[o + j] + c2 * DDPH[o + j];
          H[j] = hj;
          hp += hj * dinv[j] * PH[o + j];
        }
        const a11 = 1.0 + wh * hp;
        let converged = false;
        for (let it = 0; it < maxit; it++) {  // _newton_update
          const ddth_ = a0 * th - A_th, dth_ = B_th + a7 * ddth_;
          let s1 = 0.0, s2 = 0.0, s3 = 0.0, t1 = 0.0;
          for (let j = 0; j < N; j++) {
            const ddqj = a0 * q[j] - A[j], dqj = B[j] + a7 * ddqj;
            ddq[j] = ddqj;
            dq[j] = dqj;
            s1 += PH[o + j] * ddqj;
            s2 += DPH[o + j] * (2.0 * xd * dqj + xdd * q[j]);
            s3 += DDPH[o + j] * q[j];
            t1 += H[j] * dinv[j] * (hb * ddqj + k[j] * q[j]);
          }
          const wdd = s1 + s2 + c2 * s3, sn = Math.sin(th), cs = Math.cos(th);
          const load = e * (mcp * wdd - mpl * (ddth_ * sn + dth_ * dth_ * cs)) - mcp * g;
          const R_th = mpl * (l * ddth_ - e * wdd * sn + g * sn + xdd * cs);
          const s_ = mpl * (l * a0 - e * wdd * cs + g * cs - xdd * sn);
          const c_ = -e * mpl * (a0 * sn + ddth_ * cs + 2.0 * a1 * dth_ * cs - dth_ * dth_ * sn);
          const r_h = -e * mpl * sn;
          const hg = -t1 - hp * load;
          const det = a11 * s_ - hp * c_ * r_h;
          const eta = (hg * s_ + hp * c_ * R_th) / det;
          const d_th = (-a11 * R_th - r_h * hg) / det;
          const tot = load + wh * eta + c_ * d_th;
          th += d_th;
          let qmax = 0.0, dmax = 0.0;
          for (let j = 0; j < N; j++) {
            const dj = -dinv[j] * (hb * ddq[j] + k[j] * q[j] + PH[o + j] * tot);
            q[j] += dj;
            qmax = Math.max(qmax, Math.abs(q[j]));
            dmax = Math.max(dmax, Math.abs(dj));
          }
          if (Math.abs(d_th) <= rtol * Math.abs(th) + atol && dmax <= rtol * qmax + atol) { converged = true; break; }
        }
        ddth = a0 * th - A_th;
        dth = B_th + a7 * ddth;
        for (let j = 0; j < N; j++) {
          ddq[j] = a0 * q[j] - A[j];
          dq[j] = B[j] + a7 * ddq[j];
        }
        if (!converged) return {w: null, theta: null, status: 2, step: n, thetaMax};
      }
      // _record
      let wv = 0.0, dwv = 0.0, ddwv = 0.0;
      for (let j = 0; j < N; j++) {
        wv += tab.phOut[j] * q[j];
        dwv += tab.phOut[j] * dq[j];
        ddwv += tab.phOut[j] * ddq[j];
      }
      w[n] = wv;
      theta[n] = th;
      thetaMax = Math.max(thetaMax, Math.abs(th));
      let status = 0;
      if (!(isFinite(wv) && isFinite(dwv) && isFinite(ddwv) && isFinite(th) && isFinite(dth) && isFinite(ddth))) status = 1;
      else if (Math.abs(th) >= 0.5 * Math.PI) status = 3;
      else if (Math.abs(wv) > limit) status = 4;
      if (status) return {w: null, theta: null, status, step: n, thetaMax};
    }
    return {w, theta, status: 0, step: nt - 1, thetaMax};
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

  function argmax(c) {  // the first maximum, as numpy.argmax (cranelib.quantities' u_max)
    let k = 0;
    for (let i = 1; i < c.length; i++) if (c[i] > c[k]) k = i;
    return k;
  }

  /** The verdict on one surrogate's peak against the solver's: d = (u_sur - u_sol) / u_sol. */
  const AGREE = 0.01;
  function verdict(d) {
    const pct = fmt(Math.abs(d) * 100, 2);
    if (Math.abs(d) <= AGREE) return {text: "within " + AGREE * 100 + " % of the solver (" + (d < 0 ? "−" : "+") + pct + " %)", unsafe: false};
    return d < 0 ? {text: pct + " % low: unsafe side", unsafe: true} : {text: pct + " % high: safe side", unsafe: false};
  }

  // ------------------------------------------------------------------ the page
  const SVG = "http://www.w3.org/2000/svg";
  const M = {l: 54, r: 10, t: 10, b: 38};
  const KEYS = ["ce-sur0", "ce-sur1", "ce-sur2"];

  function el(tag, attrs, parent, ns) {
    const e = ns ? document.createElementNS(SVG, tag) : document.createElement(tag);
    Object.entries(attrs || {}).forEach(([k, v]) => e.setAttribute(k, v));
    if (parent) parent.appendChild(e);
    return e;
  }

  function refuse(root, why) { root.textContent = why; return null; }

  function mount(root) {
    const script = document.getElementById(root.dataset.model);
    if (!script) return refuse(root, "The explorer's model is missing from this page.");
    const doc = JSON.parse(script.textContent);
    if (doc.format !== "cranelib-explorer" || doc.version !== 1)
      return refuse(root, "The explorer cannot read this document (format " + doc.format + " " + doc.version + ").");
    const sol = doc.solver, surs = doc.surrogates;
    if (sol.format !== "cranelib-solver-browser" || sol.version !== 1 ||
        surs.some(s => s.model.format !== "cranelib-surrogate-browser" || s.model.version !== 2))
      return refuse(root, "The explorer cannot read the solver or a surrogate of this document.");
    const tab = solverSetup(sol), t = tab.t, model0 = surs[0].model;
    if (surs.some(s => s.model.nt !== tab.nt))
      return refuse(root, "The surrogates' time grid is not the solver's; the explorer cannot compare them.");
    const scale = model0.curve_unit === "m" ? 1e3 : 1;  // plotted in mm
    const unit = model0.curve_unit === "m" ? "mm" : (model0.curve_unit || "");
    // one drawing unit = one pixel of the page at mounting (12 px labels on a phone as on a desktop)
    const W = Math.round(Math.max(300, Math.min(640, root.clientWidth || 640))), H = Math.round(Math.min(340, 0.62 * W));
    root.textContent = "";
    // the curve and the verdict first (sticky on a phone), the inputs below
    const view = el("div", {class: "ce-view"}, root);
    const status = el("div", {class: "ce-status", role: "status", "aria-live": "polite"}, view);
    const svg = el("svg", {viewBox: "0 0 " + W + " " + H, class: "ce-plot", role: "img",
                           "aria-label": "midspan deflection u against time: the solver and the surrogates"}, view, true);
    const axes = el("g", {}, svg, true);
    const bands = surs.map((s, i) => s.model.band ? el("path", {class: "ce-band " + KEYS[i]}, svg, true) : null);
    const paths = surs.map((s, i) => el("path", {class: "ce-curve " + KEYS[i], fill: "none"}, svg, true));
    const solPath = el("path", {class: "ce-solver", fill: "none"}, svg, true);
    const legend = el("p", {class: "ce-legend"}, view);
    legend.innerHTML = '<span class="ce-key ce-key-solver"></span> solver (in this page) ' + surs.map((s, i) =>
      ' &nbsp; <span class="ce-key ce-key-curve ' + KEYS[i] + '"></span> ' + s.label +
      (s.model.band ? ' <span class="ce-key ce-key-band ' + KEYS[i] + '"></span> its ' +
                      Math.round(s.model.band.level * 100) + " % band" : "")).join("");
    const form = el("div", {class: "ce-inputs"}, root);
    const fields = model0.inputs.map((inp, j) => {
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
    save.textContent = "Download the models (JSON, " + Math.round(script.textContent.length / 1000) + " kB)";
    save.addEventListener("click", () => {  // the very text the page runs, from the page itself
      const a = el("a", {href: URL.createObjectURL(new Blob([script.textContent], {type: "application/json"})),
                         download: "crane-explorer.json"});
      a.click();
      setTimeout(() => URL.revokeObjectURL(a.href), 1000);
    });

    // y range: the surrogates' curves at the corners of the training box and at the start, widened if a curve
    // leaves it
    let ymin = Infinity, ymax = -Infinity;
    function cover(c) {
      if (!c) return;
      for (let k = 0; k < c.length; k++) { const v = c[k] * scale; if (v < ymin) ymin = v; if (v > ymax) ymax = v; }
    }
    for (let c = 0; c < (1 << model0.inputs.length); c++)
      cover(predict(model0, model0.inputs.map((inp, j) => (c >> j) & 1 ? inp.max : inp.min)).curve);
    cover([0]);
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
        el("text", {x: M.l - 6, y: sy(v) + 4, "text-anchor": "end"}, axes, true).textContent = fmt(Math.abs(v) < 1e-9 * ys ? 0 : v, 3);
      }
      const xs = niceStep(tmax - tmin, W < 500 ? 4 : 6);
      for (let v = Math.ceil(tmin / xs) * xs; v <= tmax + 1e-12; v += xs) {
        el("line", {x1: sx(v), x2: sx(v), y1: M.t, y2: H - M.b, class: "ce-grid"}, axes, true);
        el("text", {x: sx(v), y: H - M.b + 16, "text-anchor": "middle"}, axes, true).textContent = fmt(v, 3);
      }
      el("text", {x: (M.l + W - M.r) / 2, y: H - 6, "text-anchor": "middle"}, axes, true).textContent = "time t (s)";
      el("text", {x: 14, y: (M.t + H - M.b) / 2, "text-anchor": "middle",
                  transform: "rotate(-90 14 " + (M.t + H - M.b) / 2 + ")"}, axes, true).textContent =
        "midspan deflection u (" + unit + ")";
      drawnRange = [ymin, ymax];
    }

    // a path of one point per pixel column, two (the lowest and the highest) where the curve spans more than half a
    // pixel within the column: the same drawing as one point per time step, its text a few times shorter; the
    // x coordinates' text is made once per axes
    const r1 = v => Math.round(v * 10) / 10;
    let xText = null;
    function line(c, back) {
      const cols = Math.max(1, Math.round(W - M.l - M.r)), per = c.length / cols, pts = [];
      const f = (H - M.t - M.b) / (ymax - ymin) * scale;  // pixels per curve unit
      if (!xText) xText = Array.from(t, v => r1(sx(v)) + " ");
      for (let b = 0; b < cols; b++) {
        const k0 = Math.floor(b * per), k1 = Math.min(c.length, Math.max(k0 + 1, Math.floor((b + 1) * per)));
        let lo = k0, hi = k0;
        for (let k = k0 + 1; k < k1; k++) { if (c[k] < c[lo]) lo = k; if (c[k] > c[hi]) hi = k; }
        if ((c[hi] - c[lo]) * f < 0.5) pts.push(k0); else if (lo < hi) pts.push(lo, hi); else pts.push(hi, lo);
      }
      if (pts[pts.length - 1] !== c.length - 1) pts.push(c.length - 1);
      if (back) pts.reverse();
      const y0 = M.t + ymax / (ymax - ymin) * (H - M.t - M.b);  // sy(v) = y0 - f v
      let d = "";
      for (let i = 0; i < pts.length; i++) d += (i ? "L" : "M") + xText[pts[i]] + r1(y0 - f * c[pts[i]]);
      return d;
    }

    const api = {doc, models: surs.map(s => s.model), tab, x: null, curves: null, solver: null, u: null,
                 outside: [], lastUpdateMs: NaN, fields, update, root, simulate: x => simulate(tab, x),
                 predict: (i, x) => predict(surs[i].model, x)};

    function clear(cls, text) {
      paths.forEach(p => p.setAttribute("d", ""));
      bands.forEach(b => b && b.setAttribute("d", ""));
      solPath.setAttribute("d", "");
      status.className = "ce-status " + cls;
      status.textContent = text;
    }

    function line1(label, text, cls) {
      const p = el("span", {class: "ce-line" + (cls ? " " + cls : "")}, status);
      if (label) el("b", {}, p).textContent = label + ": ";
      p.appendChild(document.createTextNode(text));
    }

    function update() {
      const t0 = performance.now();
      const x = [], bad = [];
      fields.forEach(f => {
        const v = f.number.value.trim() === "" ? NaN : Number(f.number.value);
        f.box.classList.remove("ce-bad", "ce-out");
        if (!isFinite(v) || v <= 0) { bad.push(f.inp.name); f.box.classList.add("ce-bad"); }
        x.push(v);
      });
      api.x = null; api.curves = null; api.solver = null; api.u = null; api.outside = [];
      if (bad.length) {  // no curve from an invalid input: never a NaN on the screen
        clear("ce-error", bad.join(", ") + (bad.length > 1 ? " must be positive numbers" : " must be a positive number") +
                          " (in the units shown); no curve is drawn.");
        api.lastUpdateMs = performance.now() - t0;
        return api;
      }
      const res = resolution(tab, x);
      const t1 = performance.now();
      const sim = res.refuse ? null : simulate(tab, x);
      const t2 = performance.now();
      const preds = surs.map(s => predict(s.model, x));
      const t3 = performance.now();
      const outs = surs.map(s => outside(s.model, x));
      outs[0].forEach(name => fields[model0.inputs.findIndex(i => i.name === name)].box.classList.add("ce-out"));
      const before = [ymin, ymax];
      preds.forEach(p => { cover(p.curve); cover(p.lo); cover(p.hi); });
      if (sim && sim.w) cover(sim.w);
      if (!drawnRange || before[0] !== ymin || before[1] !== ymax) drawAxes();
      preds.forEach((p, i) => {
        paths[i].setAttribute("d", line(p.curve));
        if (bands[i]) bands[i].setAttribute("d", line(p.hi) + line(p.lo, true).replace("M", "L") + "Z");
      });
      solPath.setAttribute("d", sim && sim.w ? line(sim.w) : "");
      const tD = performance.now();
      status.textContent = "";
      let cls = "";
      const us = preds.map(p => p.curve[argmax(p.curve)]);
      if (!sim || !sim.w) {
        cls = "ce-error";
        line1("Solver", res.refuse ? res.refuse + "; no solver curve, so no verdict."
              : "failed at t = " + fmt(t[sim.step], 4) + " s (" + STATUS[sim.status] + "); no verdict.");
        surs.forEach((s, i) => line1(s.label, "u_max " + fmt(us[i] * scale, 3) + " " + unit + ", unchecked"));
      } else {
        const ks = argmax(sim.w), u0 = sim.w[ks];
        let wpk = 0;
        for (let k = 0; k < sim.w.length; k++) wpk = Math.max(wpk, Math.abs(sim.w[k]));
        const range = [];
        if (wpk > sol.max_deflection_per_span * sol.L) range.push("deflection beyond L/" + 1 / sol.max_deflection_per_span);
        if (sim.thetaMax > sol.max_swing_angle) range.push("swing beyond pi/3");
        line1("Solver", "u_max " + fmt(u0 * scale, 3) + " " + unit + " at t = " + fmt(t[ks], 3) + " s" +
              (range.length ? " (outside the model's range: " + range.join(", ") + ")" : "") +
              (res.warn ? " (" + res.warn + ")" : ""));
        api.u = {solver: u0, surrogates: us, diff: us.map(u => u0 > 0 ? (u - u0) / u0 : NaN)};
        surs.forEach((s, i) => {
          const v = u0 > 0 ? verdict(api.u.diff[i]) : {text: "no relative difference (the solver's peak is not downward)", unsafe: false};
          let text = "u_max " + fmt(us[i] * scale, 3) + " " + unit + ", " + v.text;
          if (preds[i].hi) {
            const lo = preds[i].lo[argmax(preds[i].lo)], hi = preds[i].hi[argmax(preds[i].hi)];
            text += "; the solver's peak is " + (u0 >= lo && u0 <= hi ? "inside" : "outside") + " its band (" +
                    fmt(lo * scale, 3) + " – " + fmt(hi * scale, 3) + " " + unit + ")";
          }
          if (outs[i].length) text += "; extrapolates in " + outs[i].join(", ");
          if (v.unsafe || outs[i].length) cls = "ce-warning";
          line1(s.label, text + ".", v.unsafe ? "ce-unsafe" : "");
        });
      }
      status.className = "ce-status " + cls;
      api.x = x; api.curves = preds.map(p => p.curve); api.bands = preds.map(p => p.hi ? [p.lo, p.hi] : null);
      api.solver = sim && sim.w ? sim : null; api.outside = outs;
      const t4 = performance.now();
      api.lastUpdateMs = t4 - t0;
      api.lastParts = {solver: t2 - t1, surrogates: t3 - t2, draw: tD - t3, other: t4 - tD + t1 - t0};
      return api;
    }

    drawAxes();
    update();
    return api;
  }

  const CraneExplorer = {predict, outside, unpack, solverSetup, simulate, verdict, mount, instances: []};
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
