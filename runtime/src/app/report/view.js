// The interactive pages of xynr (view.html of a run, compare.html, a sweep's view.html): plain
// JavaScript on canvases, no library and no network. The data sit inline in <script
// type="application/json"> elements; docs/figures.md describes the controls. window.xynrView
// exposes the page's state for the browser test.
(function () {
  "use strict";
  // the palette of the PNG figures (plot.rs), then grey and black for bounds
  var COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#000000"];
  var RUN_STYLE = [{ chain: "#1f3f8f", alpha: 1 }, { chain: "#e06000", alpha: 0.75 }];
  var SPEEDS = [0.1, 0.25, 0.5, 1, 2, 5, 10];
  var mode = document.body.getAttribute("data-mode");
  var app = document.getElementById("app");

  function el(tag, attrs, kids) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) {
      if (k === "text") e.textContent = attrs[k];
      else if (k === "class") e.className = attrs[k];
      else e.setAttribute(k, attrs[k]);
    });
    (kids || []).forEach(function (c) { e.appendChild(c); });
    return e;
  }
  function fmt(v) {
    if (v === null || v === undefined || !isFinite(v)) return "–";
    var a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(3);
    return v.toPrecision(5);
  }
  function docRect(e) {
    var r = e.getBoundingClientRect();
    return { x: r.left + window.scrollX, y: r.top + window.scrollY, w: r.width, h: r.height };
  }
  // index of the largest a[i] <= x (0 when x is before a[0])
  function below(a, x) {
    var lo = 0, hi = a.length - 1;
    if (x >= a[hi]) return hi;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (a[mid] <= x) lo = mid; else hi = mid;
    }
    return lo;
  }
  function nearest(a, x) {
    var i = below(a, x);
    return i + 1 < a.length && Math.abs(a[i + 1] - x) < Math.abs(a[i] - x) ? i + 1 : i;
  }
  // a series' value at t, linear between its (thinned) points; null outside its time span
  function valueAt(s, t) {
    var n = s.t.length;
    if (n === 0 || t < s.t[0] - 1e-12 || t > s.t[n - 1] + 1e-12) return null;
    var i = below(s.t, t);
    if (i + 1 >= n || s.t[i + 1] === s.t[i]) return s.y[i];
    var w = (t - s.t[i]) / (s.t[i + 1] - s.t[i]);
    return s.y[i] + w * (s.y[i + 1] - s.y[i]);
  }
  function setupCanvas(c, w, h) {
    var r = window.devicePixelRatio || 1;
    c.width = Math.round(w * r);
    c.height = Math.round(h * r);
    c.style.width = w + "px";
    c.style.height = h + "px";
    var g = c.getContext("2d");
    g.setTransform(r, 0, 0, r, 0, 0);
    return g;
  }
  // a tick label with the decimals its step needs
  function tickText(v, step) {
    var d = Math.max(0, Math.min(10, -Math.floor(Math.log10(step) + 1e-9)));
    if (Math.abs(v) >= 1e5 || (v !== 0 && Math.abs(v) < 1e-4)) return v.toExponential(1);
    return v.toFixed(d);
  }
  function tickStep(t) { return t.length > 1 ? t[1] - t[0] : 1; }
  // "nice" tick values covering [lo, hi]
  function ticks(lo, hi, count) {
    var span = hi - lo;
    if (!(span > 0)) return [lo];
    var step = Math.pow(10, Math.floor(Math.log10(span / count)));
    var err = span / count / step;
    if (err >= 5) step *= 5; else if (err >= 2) step *= 2;
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return out;
  }

  // ---------------------------------------------------------------- the arm and the time plots
  function Runs(all) {
    var S = { all: all, shown: [], t: 0, playing: false, speed: 1, hover: null, last: null, plots: [] };

    // passive joints P0..P_{n-1} and CP_n at frame k, from x0, y0, θ_i and the spacings
    function joints(run, k) {
      var f = run.frames, l = run.arm.l, n = run.n, p = [f.x0[k], f.y0[k]], out = [p];
      for (var i = 0; i < n; i++) {
        var th = f["th" + (i + 1)][k];
        p = [p[0] + l[i] * Math.cos(th), p[1] + l[i] * Math.sin(th)];
        out.push(p);
      }
      return out;
    }
    // the actuated links as a polyline ending at P0 (as the GIF draws them)
    function actuated(run, k) {
      var f = run.frames, a = run.arm, o = a.origin, q1 = f.q1[k], p0 = [f.x0[k], f.y0[k]];
      // a serial base: every joint's point, computed by xynr
      if (f.actuated) return f.actuated[k];
      if (a.base === "RR") return [o, [o[0] + a.a1 * Math.cos(q1), o[1] + a.a1 * Math.sin(q1)], p0];
      if (a.base === "RP") return [o, p0];
      return [[o[0] + q1, o[1]], p0];
    }
    function frameAt(run, t) { return nearest(run.frames.t, t); }
    function tEnd() {
      return Math.max.apply(null, S.shown.map(function (r) { return r.frames.t[r.frames.t.length - 1]; }));
    }

    // ---- layout
    var head = el("header");
    var controls = el("div", { class: "controls" });
    var play = el("button", { id: "play", type: "button", title: "play / pause (space)", text: "▶ play" });
    var speed = el("select", { id: "speed", title: "playback speed" });
    SPEEDS.forEach(function (s) {
      var o = el("option", { value: String(s), text: s + "×" });
      if (s === 1) o.selected = true;
      speed.appendChild(o);
    });
    var slider = el("input", { id: "slider", type: "range", min: "0", max: "1", step: "any", value: "0", "aria-label": "time" });
    var clock = el("span", { id: "clock", class: "clock" });
    controls.appendChild(play);
    controls.appendChild(el("label", { text: "speed " }, [speed]));
    controls.appendChild(slider);
    controls.appendChild(clock);
    var pickers = el("div", { class: "pickers" });
    var armBox = el("div", { class: "arm" });
    var armCanvas = el("canvas", { id: "arm" });
    var armNote = el("div", { class: "note" });
    armBox.appendChild(armCanvas);
    armBox.appendChild(armNote);
    var plotBox = el("div", { class: "plots" });
    app.appendChild(head);
    if (mode === "compare") app.appendChild(pickers);
    app.appendChild(controls);
    app.appendChild(el("div", { class: "main" }, [armBox, plotBox]));

    function header() {
      head.innerHTML = "";
      if (mode === "compare") {
        head.appendChild(el("h1", { text: "Compare two runs" }));
        head.appendChild(el("p", { text: "Run A solid, run B dashed and orange in the arm view; one timeline. Pick any two runs of this output directory." }));
      } else {
        var r = S.shown[0];
        head.appendChild(el("h1", { text: r.name + ": interactive view" }));
        if (r.description) head.appendChild(el("p", { text: r.description }));
      }
      S.shown.forEach(function (r, k) {
        var s = r.summary;
        head.appendChild(el("p", {
          class: "summary",
          text: (mode === "compare" ? (k ? "B " : "A ") + r.name + ": " : "") + "n = " + r.n + ", T = " + fmt(r.duration) + " s, " + r.rows +
            " CSV rows; max CP error " + fmt(s.maxError) + " m, final " + fmt(s.finalError) + " m, peak |a| " + fmt(s.peakA) +
            " m/s², min ζ_i^(0) " + s.minZeta.map(fmt).join(", ") + " m/s²; status " + s.status
        }));
      });
    }

    // ---- the arm view
    var arm = { g: null, w: 0, h: 0, map: null };
    function armBounds() {
      var xs = [], ys = [];
      S.shown.forEach(function (r) {
        var f = r.frames;
        xs.push(r.arm.origin[0]); ys.push(r.arm.origin[1]);
        var step = Math.max(1, Math.floor(f.t.length / 400));
        for (var k = 0; k < f.t.length; k += step) {
          joints(r, k).concat(actuated(r, k)).forEach(function (p) { xs.push(p[0]); ys.push(p[1]); });
          xs.push(f.cpx_ref[k]); ys.push(f.cpy_ref[k]);
        }
      });
      var x0 = Math.min.apply(null, xs), x1 = Math.max.apply(null, xs), y0 = Math.min.apply(null, ys), y1 = Math.max.apply(null, ys);
      var cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, sx = Math.max(x1 - x0, 1e-6) * 1.12, sy = Math.max(y1 - y0, 1e-6) * 1.12;
      var m = 30, aw = arm.w - 2 * m, ah = arm.h - 2 * m;
      var scale = Math.min(aw / sx, ah / sy);
      return {
        scale: scale,
        x: function (x) { return arm.w / 2 + (x - cx) * scale; },
        y: function (y) { return arm.h / 2 - (y - cy) * scale; },
        wx: [cx - arm.w / 2 / scale, cx + arm.w / 2 / scale],
        wy: [cy - arm.h / 2 / scale, cy + arm.h / 2 / scale]
      };
    }
    function path(g, pts, M) {
      g.beginPath();
      pts.forEach(function (p, i) { if (i) g.lineTo(M.x(p[0]), M.y(p[1])); else g.moveTo(M.x(p[0]), M.y(p[1])); });
    }
    function drawArm() {
      var g = arm.g, M = arm.map;
      g.clearRect(0, 0, arm.w, arm.h);
      g.fillStyle = "#fff";
      g.fillRect(0, 0, arm.w, arm.h);
      // grid, metres
      g.strokeStyle = "#eee"; g.fillStyle = "#888"; g.lineWidth = 1; g.font = "11px sans-serif";
      var tx = ticks(M.wx[0], M.wx[1], 8), ty = ticks(M.wy[0], M.wy[1], 8);
      tx.forEach(function (x) {
        g.beginPath(); g.moveTo(M.x(x), 0); g.lineTo(M.x(x), arm.h); g.stroke(); g.fillText(tickText(x, tickStep(tx)), M.x(x) + 2, arm.h - 4);
      });
      ty.forEach(function (y) {
        g.beginPath(); g.moveTo(0, M.y(y)); g.lineTo(arm.w, M.y(y)); g.stroke(); g.fillText(tickText(y, tickStep(ty)), 2, M.y(y) - 2);
      });
      S.state = [];
      S.shown.forEach(function (r, ri) {
        var f = r.frames, k = frameAt(r, S.t), st = RUN_STYLE[ri], a = r.arm, o = a.origin;
        g.globalAlpha = st.alpha;
        // the base's limits: the reach annulus of an RR base, the rail of a slide
        g.setLineDash([3, 4]); g.strokeStyle = "#aaa"; g.lineWidth = 1;
        if (a.base === "RR") {
          [a.a1 + a.a2, Math.abs(a.a1 - a.a2)].forEach(function (rad) {
            if (rad > 0) { g.beginPath(); g.arc(M.x(o[0]), M.y(o[1]), rad * M.scale, 0, 2 * Math.PI); g.stroke(); }
          });
        } else if (a.base === "PR" || a.base === "PP") {
          var lo = Math.min(0, Math.min.apply(null, f.q1)), hi = Math.max(0, Math.max.apply(null, f.q1));
          g.setLineDash([]); g.lineWidth = 4; g.strokeStyle = "#bbb";
          path(g, [[o[0] + lo, o[1]], [o[0] + hi, o[1]]], M); g.stroke();
        }
        // planned CP path (dashed) and the actual one so far (solid)
        g.setLineDash([6, 4]); g.lineWidth = 1.5; g.strokeStyle = ri ? "#c08040" : "#555";
        path(g, f.t.map(function (_, i) { return [f.cpx_ref[i], f.cpy_ref[i]]; }), M); g.stroke();
        g.setLineDash(ri ? [2, 3] : []); g.strokeStyle = ri ? "#ff9a40" : "#d62728"; g.lineWidth = 1.5;
        path(g, f.t.slice(0, k + 1).map(function (_, i) { return [f.cpx[i], f.cpy[i]]; }), M); g.stroke();
        g.setLineDash([]);
        // actuated links
        var act = actuated(r, k);
        g.strokeStyle = "#444"; g.lineWidth = 6; g.lineCap = "round";
        path(g, act, M); g.stroke();
        g.fillStyle = "#444"; g.fillRect(M.x(o[0]) - 6, M.y(o[1]) - 6, 12, 12);
        // passive chain
        var js = joints(r, k);
        g.strokeStyle = st.chain; g.lineWidth = 4; g.setLineDash(ri ? [8, 4] : []);
        path(g, js, M); g.stroke(); g.setLineDash([]);
        js.forEach(function (p, i) {
          g.beginPath(); g.arc(M.x(p[0]), M.y(p[1]), i === js.length - 1 ? 5 : 4, 0, 2 * Math.PI);
          g.fillStyle = i === js.length - 1 ? (ri ? "#ff7f0e" : "#d62728") : "#fff"; g.fill();
          g.strokeStyle = st.chain; g.lineWidth = 2; g.stroke();
        });
        // planned CP_n now (hollow)
        g.beginPath(); g.arc(M.x(f.cpx_ref[k]), M.y(f.cpy_ref[k]), 7, 0, 2 * Math.PI); g.strokeStyle = "#555"; g.lineWidth = 1.5; g.stroke();
        g.globalAlpha = 1;
        var cfg = { x0: f.x0[k], y0: f.y0[k], q1: f.q1[k], q2: f.q2[k], th: [] };
        for (var i = 1; i <= r.n; i++) cfg.th.push(f["th" + i][k]);
        S.state.push({ name: r.name, frame: k, row: f.row[k], t: f.t[k], config: cfg, joints: js, actuated: act, cpRef: [f.cpx_ref[k], f.cpy_ref[k]] });
      });
      armNote.textContent = S.state.map(function (s, i) {
        var f = S.shown[i].frames;
        return (mode === "compare" ? (i ? "B: " : "A: ") : "") + "t = " + s.t.toFixed(4) + " s (CSV row " + s.row + "), |e| = " + fmt(Math.hypot(f.ex[s.frame], f.ey[s.frame])) + " m";
      }).join("   ") + ". Links: actuated grey, passive blue, CP_n red; planned CP path dashed, ○ planned CP_n now.";
    }

    // ---- the time plots
    var PAD = { l: 64, r: 12, t: 8, b: 22 };
    function makePlots() {
      plotBox.innerHTML = "";
      S.plots = [];
      var ids = [];
      S.shown.forEach(function (r) { r.plots.forEach(function (p) { if (ids.indexOf(p.id) < 0) ids.push(p.id); }); });
      ids.forEach(function (id) {
        var parts = S.shown.map(function (r, ri) {
          var p = r.plots.filter(function (q) { return q.id === id; })[0];
          return p ? { run: ri, plot: p } : null;
        }).filter(Boolean);
        var first = parts[0].plot;
        var P = { id: id, title: first.title, canLog: first.canLog, log: first.log, series: [], hidden: {} };
        parts.forEach(function (pp) {
          pp.plot.series.forEach(function (s) { P.series.push({ run: pp.run, s: s }); });
        });
        if (mode === "compare") P.series.forEach(function (x) { if (x.s.role === "nominal") P.hidden[x.s.label] = true; });
        var sec = el("section", { class: "plot", "data-id": id });
        var bar = el("div", { class: "bar" }, [el("h3", { text: P.title })]);
        var labels = [];
        P.series.forEach(function (x) { if (labels.indexOf(x.s.label) < 0) labels.push(x.s.label); });
        labels.forEach(function (lab) {
          var x = P.series.filter(function (y) { return y.s.label === lab; })[0].s;
          var cb = el("input", { type: "checkbox", "data-label": lab });
          cb.checked = !P.hidden[lab];
          cb.addEventListener("change", function () { P.hidden[lab] = !cb.checked; P.dirty = true; render(); });
          var sw = el("span", { class: "swatch" + (x.role === "nominal" ? " dashed" : "") });
          sw.style.borderColor = COLORS[x.color % COLORS.length];
          bar.appendChild(el("label", { class: "toggle" }, [cb, sw, document.createTextNode(lab)]));
        });
        if (P.canLog) {
          var lg = el("input", { type: "checkbox", class: "log" });
          lg.checked = P.log;
          lg.addEventListener("change", function () { P.log = lg.checked; P.dirty = true; render(); });
          bar.appendChild(el("label", { class: "toggle logbox" }, [lg, document.createTextNode("log scale")]));
        }
        P.canvas = el("canvas");
        P.readout = el("div", { class: "readout" });
        sec.appendChild(bar);
        sec.appendChild(P.canvas);
        sec.appendChild(P.readout);
        plotBox.appendChild(sec);
        P.canvas.addEventListener("mousemove", function (ev) {
          var b = P.canvas.getBoundingClientRect(), x = ev.clientX - b.left;
          S.hover = P.map ? P.map.tOf(x) : null; render();
        });
        P.canvas.addEventListener("mouseleave", function () { S.hover = null; render(); });
        P.canvas.addEventListener("click", function (ev) {
          var b = P.canvas.getBoundingClientRect();
          if (P.map) seek(P.map.tOf(ev.clientX - b.left));
        });
        P.dirty = true;
        S.plots.push(P);
      });
    }
    function yOf(P, v) { return P.log ? (v === null ? null : Math.abs(v)) : v; }
    function drawStatic(P) {
      var w = P.w, h = P.h, T = tEnd();
      if (!P.layer) P.layer = document.createElement("canvas");
      var g = setupCanvas(P.layer, w, h);
      g.fillStyle = "#fff"; g.fillRect(0, 0, w, h);
      var lo = Infinity, hi = -Infinity;
      P.series.forEach(function (x) {
        if (P.hidden[x.s.label]) return;
        x.s.y.forEach(function (v) {
          var y = yOf(P, v);
          if (P.log && !(y > 0)) return;
          if (y < lo) lo = y;
          if (y > hi) hi = y;
        });
      });
      if (!isFinite(lo)) { lo = P.log ? 1e-3 : -1; hi = P.log ? 1 : 1; }
      if (P.log) {
        lo = Math.pow(10, Math.floor(Math.log10(lo))); hi = Math.pow(10, Math.ceil(Math.log10(hi)));
        if (hi <= lo) hi = lo * 10;
      } else {
        if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) { var c = lo; lo = c - Math.max(Math.abs(c) * 0.05, 1e-9); hi = c + Math.max(Math.abs(c) * 0.05, 1e-9); }
        var pad = (hi - lo) * 0.05; lo -= pad; hi += pad;
      }
      var pw = w - PAD.l - PAD.r, ph = h - PAD.t - PAD.b;
      var fy = P.log
        ? function (v) { return PAD.t + ph * (1 - (Math.log10(Math.max(v, lo * 1e-3)) - Math.log10(lo)) / (Math.log10(hi) - Math.log10(lo))); }
        : function (v) { return PAD.t + ph * (1 - (v - lo) / (hi - lo)); };
      var fx = function (t) { return PAD.l + pw * t / T; };
      P.map = { x: fx, y: fy, tOf: function (x) { return Math.min(T, Math.max(0, (x - PAD.l) / pw * T)); }, area: [PAD.l, PAD.t, pw, ph] };
      // grid and axes
      g.font = "11px sans-serif"; g.lineWidth = 1;
      g.strokeStyle = "#eee"; g.fillStyle = "#555"; g.textAlign = "right";
      // log scale: a line per decade, at most six of them labelled
      var yt = P.log ? (function () { var a = [], e0 = Math.log10(lo), e1 = Math.log10(hi), k = Math.ceil((e1 - e0) / 6); for (var e = e0; e <= e1 + 1e-9; e += k) a.push(Math.pow(10, Math.round(e))); return a; })() : ticks(lo, hi, 5);
      yt.forEach(function (v) { var y = fy(v); g.beginPath(); g.moveTo(PAD.l, y); g.lineTo(w - PAD.r, y); g.stroke(); g.fillText(P.log ? v.toExponential(0) : tickText(v, tickStep(yt)), PAD.l - 4, y + 4); });
      g.textAlign = "center";
      var xt = ticks(0, T, 10);
      xt.forEach(function (t) { var x = fx(t); g.beginPath(); g.moveTo(x, PAD.t); g.lineTo(x, PAD.t + ph); g.stroke(); g.fillText(tickText(t, tickStep(xt)), x, h - 6); });
      g.textAlign = "left";
      g.strokeStyle = "#999"; g.strokeRect(PAD.l, PAD.t, pw, ph);
      // series
      g.save(); g.beginPath(); g.rect(PAD.l, PAD.t, pw, ph); g.clip();
      P.series.forEach(function (x) {
        x.drawn = 0;
        if (P.hidden[x.s.label]) return;
        var s = x.s;
        g.strokeStyle = COLORS[s.color % COLORS.length];
        g.lineWidth = s.role === "actual" ? 1.6 : 1.2;
        var dash = s.role === "actual" ? [] : s.role === "nominal" ? [6, 4] : [2, 3];
        if (x.run === 1) dash = s.role === "actual" ? [10, 3, 2, 3] : [3, 6];
        g.setLineDash(dash);
        g.globalAlpha = x.run === 1 ? 0.8 : 1;
        g.beginPath();
        var pen = false;
        for (var i = 0; i < s.t.length; i++) {
          var v = yOf(P, s.y[i]);
          if (P.log && !(v > 0)) { pen = false; continue; }
          var X = fx(s.t[i]), Y = fy(v);
          if (pen) g.lineTo(X, Y); else g.moveTo(X, Y);
          pen = true; x.drawn++;
        }
        g.stroke();
      });
      g.restore(); g.setLineDash([]); g.globalAlpha = 1;
      P.dirty = false;
    }
    var eager = false;
    function later() {
      if (S.pending) return;
      S.pending = setTimeout(function () {
        S.pending = null;
        var P = S.plots.filter(function (q) { return q.dirty; })[0];
        if (!P) return;
        eager = true; drawPlot(P); eager = false;
        later();
      }, 0);
    }
    function drawPlot(P) {
      var w = Math.max(320, plotBox.clientWidth - 4), h = 170;
      if (P.w !== w || P.h !== h) { P.w = w; P.h = h; P.g = setupCanvas(P.canvas, w, h); P.dirty = true; }
      if (P.dirty) {
        // when the page opens (and for plots below the window) the curves are drawn a moment
        // later, one plot per task, so the page answers the slider and the keys at once
        var top = P.canvas.getBoundingClientRect().top;
        if (!eager && (S.booting || top > window.innerHeight || top + P.h < 0)) { later(); return; }
        drawStatic(P);
      }
      var g = P.g, r = window.devicePixelRatio || 1;
      g.setTransform(1, 0, 0, 1, 0, 0); g.drawImage(P.layer, 0, 0); g.setTransform(r, 0, 0, r, 0, 0);
      var a = P.map.area, tc = S.hover === null ? S.t : S.hover;
      function vline(t, style) { var x = P.map.x(t); g.strokeStyle = style; g.lineWidth = 1; g.beginPath(); g.moveTo(x, a[1]); g.lineTo(x, a[1] + a[3]); g.stroke(); }
      vline(S.t, "#000");
      if (S.hover !== null) vline(S.hover, "#999");
      // markers and the readout at the cursor: actual and nominal of each quantity
      var rows = {};
      var order = [];
      P.series.forEach(function (x) {
        if (P.hidden[x.s.label]) return;
        var v = valueAt(x.s, tc);
        var y = yOf(P, v);
        if (y !== null && (!P.log || y > 0)) {
          g.beginPath(); g.arc(P.map.x(tc), P.map.y(y), 3, 0, 2 * Math.PI); g.fillStyle = COLORS[x.s.color % COLORS.length]; g.fill();
        }
        var key = (mode === "compare" ? (x.run ? "B " : "A ") : "") + x.s.name;
        if (!rows[key]) { rows[key] = { color: x.s.color }; order.push(key); }
        rows[key][x.s.role] = v;
      });
      P.readout.innerHTML = "";
      P.readout.appendChild(el("span", { class: "rt", text: (S.hover === null ? "at t = " : "hover t = ") + tc.toFixed(4) + " s:" }));
      order.forEach(function (k) {
        var r0 = rows[k], txt;
        if (r0.actual !== undefined) txt = k + " = " + fmt(r0.actual) + (r0.nominal !== undefined ? " (nominal " + fmt(r0.nominal) + ")" : "");
        else if (r0.nominal !== undefined) txt = k + " nominal = " + fmt(r0.nominal);
        else txt = k + " = " + fmt(r0.bound);
        var sp = el("span", { text: txt });
        sp.style.color = COLORS[r0.color % COLORS.length];
        P.readout.appendChild(sp);
      });
    }

    // ---- time, playback and keys
    function seek(t) {
      S.t = Math.min(tEnd(), Math.max(0, +t));
      render();
    }
    function step(dir) {
      var f = S.shown[0].frames.t, k = frameAt(S.shown[0], S.t);
      seek(f[Math.min(f.length - 1, Math.max(0, k + dir))]);
    }
    function setPlaying(on) {
      if (on && S.t >= tEnd()) S.t = 0;
      S.playing = on; S.last = null;
      play.textContent = on ? "❚❚ pause" : "▶ play";
      if (on) requestAnimationFrame(tick);
      render();
    }
    function tick(now) {
      if (!S.playing) return;
      if (S.last !== null) {
        S.t += (now - S.last) / 1000 * S.speed;
        if (S.t >= tEnd()) { S.t = tEnd(); setPlaying(false); return; }
      }
      S.last = now;
      render();
      requestAnimationFrame(tick);
    }
    play.addEventListener("click", function () { setPlaying(!S.playing); });
    speed.addEventListener("change", function () { S.speed = +speed.value; render(); });
    slider.addEventListener("input", function () { seek(+slider.value); });
    document.addEventListener("keydown", function (ev) {
      var tag = ev.target && ev.target.tagName;
      if (tag === "SELECT" || (tag === "INPUT" && ev.target.type === "checkbox" && ev.key !== " ")) return;
      if (ev.key === "ArrowRight" || ev.key === "ArrowUp") { step(1); ev.preventDefault(); }
      else if (ev.key === "ArrowLeft" || ev.key === "ArrowDown") { step(-1); ev.preventDefault(); }
      else if (ev.key === " " || ev.key === "Spacebar") { setPlaying(!S.playing); ev.preventDefault(); }
      else if (ev.key === "Home") { seek(0); ev.preventDefault(); }
      else if (ev.key === "End") { seek(tEnd()); ev.preventDefault(); }
    }, true);

    // sizes from the window's width (a taller window changes nothing: each plot redraws only
    // when its width changes)
    function layout() {
      var aw = Math.max(300, Math.min(armBox.clientWidth || 480, 640));
      if (aw !== arm.w || !arm.g) {
        arm.w = aw; arm.h = Math.round(aw * 0.85);
        arm.g = setupCanvas(armCanvas, arm.w, arm.h);
      }
      arm.map = armBounds();
      slider.max = String(tEnd());
      slider.step = "any";
    }
    function render() {
      if (!S.shown.length) return;
      slider.value = String(S.t);
      clock.textContent = "t = " + S.t.toFixed(4) + " / " + tEnd().toFixed(4) + " s";
      drawArm();
      S.plots.forEach(drawPlot);
    }
    function show(list) {
      S.shown = list;
      header();
      makePlots();
      layout();
      S.t = Math.min(S.t, tEnd());
      S.booting = true;
      render();
      S.booting = false;
    }
    if (mode === "compare") {
      var selA = el("select", { id: "runA" }), selB = el("select", { id: "runB" });
      all.forEach(function (r, i) {
        selA.appendChild(el("option", { value: String(i), text: r.name }));
        selB.appendChild(el("option", { value: String(i), text: r.name }));
      });
      selB.value = "1";
      var pick = function () { show([all[+selA.value], all[+selB.value]]); };
      selA.addEventListener("change", pick); selB.addEventListener("change", pick);
      pickers.appendChild(el("label", { text: "run A " }, [selA]));
      pickers.appendChild(el("label", { text: " run B " }, [selB]));
      pick();
    } else {
      show([all[0]]);
    }
    window.addEventListener("resize", function () { layout(); render(); });
    window.addEventListener("scroll", function () { if (S.plots.some(function (q) { return q.dirty; })) render(); });

    return {
      state: function () {
        return {
          mode: mode, t: S.t, playing: S.playing, speed: S.speed, end: tEnd(),
          // every plot drawn (those below the window are drawn just after the page is ready)
          complete: S.plots.every(function (q) { return !q.dirty; }),
          runs: S.state,
          arm: docRect(armCanvas),
          plots: S.plots.map(function (P) {
            var b = docRect(P.canvas), a = [PAD.l, PAD.t, P.w - PAD.l - PAD.r, P.h - PAD.t - PAD.b];
            return {
              id: P.id, title: P.title, log: P.log,
              area: { x: b.x + a[0], y: b.y + a[1], w: a[2], h: a[3] },
              series: P.series.map(function (x) {
                return { label: x.s.label, name: x.s.name, role: x.s.role, run: S.shown[x.run].name, points: x.s.t.length, visible: !P.hidden[x.s.label], drawn: x.drawn };
              })
            };
          })
        };
      },
      seek: seek,
      // the y values the page holds for series `label` of plot `id` (run A's)
      series: function (id, label) {
        var P = S.plots.filter(function (q) { return q.id === id; })[0];
        var x = P && P.series.filter(function (y) { return y.s.label === label && y.run === 0; })[0];
        return x ? x.s.y : null;
      },
      select: function (a, b) {
        if (mode !== "compare") return;
        var names = all.map(function (r) { return r.name; });
        document.getElementById("runA").value = String(names.indexOf(a));
        document.getElementById("runB").value = String(names.indexOf(b));
        show([all[names.indexOf(a)], all[names.indexOf(b)]]);
      }
    };
  }

  // ---------------------------------------------------------------- a robustness sweep
  function Robust(d) {
    var plots = [];
    app.appendChild(el("h1", { text: d.name + ": robustness, explorable" }));
    app.appendChild(el("p", { text: "Command: " + d.command + ". A trial succeeds (filled circle) when its run completes and its final CP error is below " + d.threshold + " m (dashed line); a cross fails. Hover a trial for its parameters." }));
    var tip = el("div", { class: "tip", id: "tip" });
    document.body.appendChild(tip);
    var W = Math.max(480, Math.min(980, (app.clientWidth || 980) - 4)), H = 260, PAD = { l: 70, r: 16, t: 10, b: 34 };
    d.scores.forEach(function (sc) {
      var trials = d.trials.filter(function (x) { return x.criterion === sc.criterion; });
      // the model criterion: factors on m, d, I and the hinge offsets on different x scales
      var groups = sc.criterion === "model"
        ? [["factor on the plant's value (1 = nominal)", trials.filter(function (x) { return x.parameter.indexOf("hinge") !== 0; })],
           ["hinge offset / joint spacing", trials.filter(function (x) { return x.parameter.indexOf("hinge") === 0; })]]
        : [[sc.label, trials]];
      var sec = el("section", { class: "plot robust", "data-criterion": sc.criterion });
      sec.appendChild(el("h3", { text: sc.criterion + ": score " + sc.score.toFixed(3) + " (" + sc.values + " values, " + sc.trials + " trials)" }));
      app.appendChild(sec);
      groups.forEach(function (gr) {
        if (!gr[1].length) return;
        var c = el("canvas");
        sec.appendChild(el("div", { class: "xlabel", text: gr[0] }));
        sec.appendChild(c);
        var g = setupCanvas(c, W, H);
        var xs = gr[1].map(function (x) { return x.value; });
        var x0 = Math.min.apply(null, xs), x1 = Math.max.apply(null, xs);
        var pad = x1 > x0 ? 0.04 * (x1 - x0) : 0.1 * Math.max(Math.abs(x0), 1e-3);
        x0 -= pad; x1 += pad;
        var es = gr[1].map(function (x) { return x.finalError; }).filter(function (e) { return e !== null && e > 0; }).concat([d.threshold]);
        var lo = Math.pow(10, Math.floor(Math.log10(Math.min.apply(null, es)))), hi = Math.pow(10, Math.ceil(Math.log10(Math.max.apply(null, es))));
        if (hi <= lo) hi = lo * 10;
        var pw = W - PAD.l - PAD.r, ph = H - PAD.t - PAD.b;
        var fx = function (v) { return PAD.l + pw * (v - x0) / (x1 - x0); };
        var fy = function (e) { var v = e !== null && e > 0 ? Math.min(Math.max(e, lo), hi) : hi; return PAD.t + ph * (1 - (Math.log10(v) - Math.log10(lo)) / (Math.log10(hi) - Math.log10(lo))); };
        g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
        g.font = "11px sans-serif"; g.strokeStyle = "#eee"; g.fillStyle = "#555"; g.textAlign = "right";
        for (var e = Math.log10(lo); e <= Math.log10(hi) + 1e-9; e++) { var y = fy(Math.pow(10, e)); g.beginPath(); g.moveTo(PAD.l, y); g.lineTo(W - PAD.r, y); g.stroke(); g.fillText(Math.pow(10, e).toExponential(0), PAD.l - 4, y + 4); }
        g.textAlign = "center";
        var xt = ticks(x0, x1, 8);
        xt.forEach(function (v) { var x = fx(v); g.beginPath(); g.moveTo(x, PAD.t); g.lineTo(x, PAD.t + ph); g.stroke(); g.fillText(tickText(v, tickStep(xt)), x, H - PAD.b + 14); });
        g.fillText("final CP error (m), log scale", PAD.l + pw / 2, H - 4);
        g.strokeStyle = "#999"; g.strokeRect(PAD.l, PAD.t, pw, ph);
        g.setLineDash([8, 5]); g.strokeStyle = "#000"; g.beginPath(); g.moveTo(PAD.l, fy(d.threshold)); g.lineTo(W - PAD.r, fy(d.threshold)); g.stroke(); g.setLineDash([]);
        var labels = [];
        gr[1].forEach(function (x) {
          var lab = sc.criterion === "model" ? x.parameter : "repetition " + (x.repetition + 1);
          if (labels.indexOf(lab) < 0) labels.push(lab);
        });
        var pts = [];
        gr[1].forEach(function (x) {
          var lab = sc.criterion === "model" ? x.parameter : "repetition " + (x.repetition + 1);
          var col = COLORS[labels.indexOf(lab) % 8], px = fx(x.value), py = fy(x.finalError);
          g.strokeStyle = col; g.fillStyle = col; g.lineWidth = 2;
          if (x.success) { g.beginPath(); g.arc(px, py, 4, 0, 2 * Math.PI); g.fill(); }
          else { g.beginPath(); g.moveTo(px - 5, py - 5); g.lineTo(px + 5, py + 5); g.moveTo(px + 5, py - 5); g.lineTo(px - 5, py + 5); g.stroke(); }
          pts.push({ px: px, py: py, trial: x, label: lab });
        });
        // legend
        g.textAlign = "left";
        labels.forEach(function (lab, i) { g.fillStyle = COLORS[i % 8]; g.fillText("● " + lab, PAD.l + 8 + (i % 4) * 150, PAD.t + 14 + Math.floor(i / 4) * 14); });
        var P = { criterion: sc.criterion, score: sc.score, canvas: c, pts: pts, area: [PAD.l, PAD.t, pw, ph] };
        plots.push(P);
        c.addEventListener("mousemove", function (ev) {
          var b = c.getBoundingClientRect(), mx = ev.clientX - b.left, my = ev.clientY - b.top, best = null, bd = 100;
          pts.forEach(function (p) { var dd = (p.px - mx) * (p.px - mx) + (p.py - my) * (p.py - my); if (dd < bd) { bd = dd; best = p; } });
          if (!best) { tip.style.display = "none"; return; }
          var x = best.trial;
          tip.textContent = sc.criterion + ": " + x.parameter + " = " + x.value + ", repetition " + (x.repetition + 1) + ", seed " + x.seed +
            "; final CP error " + (x.finalError === null ? "none" : fmt(x.finalError)) + " m, max " + (x.maxError === null ? "none" : fmt(x.maxError)) + " m; " +
            (x.success ? "success" : "failure") + " (" + x.stop + ")";
          tip.style.display = "block";
          tip.style.left = (ev.pageX + 12) + "px"; tip.style.top = (ev.pageY + 12) + "px";
        });
        c.addEventListener("mouseleave", function () { tip.style.display = "none"; });
      });
    });
    return {
      state: function () {
        return {
          mode: mode,
          tip: tip.style.display === "block" ? tip.textContent : null,
          plots: plots.map(function (P) {
            var b = docRect(P.canvas);
            return {
              criterion: P.criterion, score: P.score,
              area: { x: b.x + P.area[0], y: b.y + P.area[1], w: P.area[2], h: P.area[3] },
              points: P.pts.map(function (p) { return { x: b.x + p.px, y: b.y + p.py, parameter: p.trial.parameter, value: p.trial.value, success: p.trial.success }; })
            };
          })
        };
      }
    };
  }

  var t0 = performance.now();
  var view;
  try {
    if (mode === "robust") {
      view = Robust(JSON.parse(document.querySelector("script.xynr-robust").textContent));
    } else {
      view = Runs(Array.prototype.map.call(document.querySelectorAll("script.xynr-run"), function (s) { return JSON.parse(s.textContent); }));
    }
  } catch (e) {
    app.appendChild(el("p", { class: "error", text: "The view could not start: " + e }));
    throw e;
  }
  // from the start of navigation to the first drawing done (ms): the time to interactive
  view.readyAt = performance.now();
  view.ready = true;
  // the script's own time from parsing the data to the first drawing (ms)
  view.startMs = performance.now() - t0;
  window.xynrView = view;
})();
