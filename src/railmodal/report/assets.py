"""Style sheet and script inlined into every report page (no external resources).

Kept as Python strings so that they ship with the package without package-data rules.
The script expects ``Plotly`` (inlined before it) and the element structure written by
:mod:`railmodal.report.document`.
"""

REPORT_CSS = r"""
:root { --ink: #1d2430; --muted: #5b6473; --line: #d8dde5; --accent: #1f4e8c;
        --ok: #e3f4e8; --bad: #fbe3e3; --warn: #fff3d6; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #f5f7fa;
       font: 14px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial,
       sans-serif; }
header { background: var(--accent); color: #fff; padding: 18px 32px 14px; }
header h1 { margin: 0; font-size: 24px; font-weight: 600; }
header .subtitle { margin: 4px 0 0; font-size: 15px; opacity: 0.95; }
header .meta { margin: 6px 0 0; font-size: 12px; opacity: 0.8; }
nav { background: #fff; border-bottom: 1px solid var(--line); padding: 6px 32px; }
nav ol { margin: 0; padding: 0; list-style: none; display: flex; flex-wrap: wrap; gap: 4px 18px; }
nav a { color: var(--accent); text-decoration: none; font-size: 13px; }
nav a:hover { text-decoration: underline; }
main { max-width: 1280px; margin: 0 auto; padding: 12px 24px 40px; }
section { background: #fff; border: 1px solid var(--line); border-radius: 6px;
          margin: 18px 0; padding: 6px 22px 18px; }
section h2 { font-size: 19px; font-weight: 600; margin: 12px 0 8px;
             border-bottom: 1px solid var(--line); padding-bottom: 6px; }
p { margin: 8px 0; max-width: 95ch; }
code { background: #eef1f5; padding: 0 4px; border-radius: 3px; font-size: 90%; }
figure { margin: 14px 0; }
figcaption { color: var(--muted); font-size: 13px; margin-top: 4px; }
.rm-plot { width: 100%; min-height: 360px; }
.rm-image img { max-width: 100%; height: auto; border: 1px solid var(--line); }
.rm-gallery-choice { font-size: 13px; color: var(--muted); }
.rm-gallery-choice select { font: inherit; margin-left: 6px; padding: 2px 4px; }
.rm-table-wrap { overflow-x: auto; }
table.rm-table { border-collapse: collapse; font-size: 13px; margin: 8px 0;
                 font-variant-numeric: tabular-nums; }
table.rm-table caption { text-align: left; font-weight: 600; padding: 4px 0; }
table.rm-table th, table.rm-table td { border-bottom: 1px solid var(--line); padding: 3px 10px;
                                       text-align: left; white-space: nowrap; }
table.rm-table th { background: #eef1f5; font-weight: 600; }
table.rm-table td.num { text-align: right; }
table.sortable th { cursor: pointer; user-select: none; }
table.sortable th[data-sort="asc"]::after { content: " ▲"; font-size: 10px; }
table.sortable th[data-sort="desc"]::after { content: " ▼"; font-size: 10px; }
tr.verdict-ok td { background: var(--ok); }
tr.verdict-bad td { background: var(--bad); }
tr.verdict-warn td { background: var(--warn); }
.rm-picked { border: 1px solid var(--line); border-radius: 4px; padding: 6px 10px;
             background: #fbfcfd; }
.rm-picked-head { font-size: 13px; color: var(--muted); }
.rm-picked-head b { color: var(--ink); }
.rm-count { display: inline-block; min-width: 1.6em; text-align: center; background: var(--accent);
            color: #fff; border-radius: 9px; padding: 0 6px; font-size: 12px; }
.rm-buttons { float: right; }
.rm-buttons button, .rm-picked td button { font: inherit; font-size: 12px; margin-left: 6px;
            border: 1px solid var(--line); background: #fff; border-radius: 3px; cursor: pointer;
            padding: 1px 8px; }
.rm-buttons button:hover, .rm-picked td button:hover { background: #eef1f5; }
details.rm-settings { margin: 10px 0; font-size: 13px; }
details.rm-settings summary { cursor: pointer; font-weight: 600; color: var(--muted); }
table.rm-kv { border-collapse: collapse; margin: 4px 0 0 12px; }
table.rm-kv th { text-align: left; font-weight: normal; color: var(--muted);
                 padding: 1px 14px 1px 0;
                 font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size: 12px; }
table.rm-kv td { padding: 1px 0; font-family: ui-monospace, "DejaVu Sans Mono", monospace;
                 font-size: 12px; }
@media print { nav, .rm-buttons, .updatemenu-container { display: none; }
               body { background: #fff; } section { break-inside: avoid; } }
"""

REPORT_JS = r"""
(function () {
  "use strict";
  var RM = {ready: false, figures: {}, picked: {}, errors: [], handlers: {}};
  window.railmodal = RM;
  var CONFIG = {responsive: true, displaylogo: false, showLink: false, showSendToCloud: false,
                showEditInChartStudio: false, typesetMath: false,
                toImageButtonOptions: {format: "png", scale: 2}};

  function readSpec(id) { return JSON.parse(document.getElementById(id).textContent); }

  // Frames of a harmonic motion computed here rather than stored in the page:
  // position(θ_k) = base + re·cos θ_k − im·sin θ_k, θ_k = 2πk / n (= Re((re + i·im) e^{iθ_k})).
  function harmonicFrames(h) {
    var frames = [];
    var n = h.base.x.length;
    for (var k = 0; k < h.n_frames; k++) {
      var theta = 2 * Math.PI * k / h.n_frames, c = Math.cos(theta), s = Math.sin(theta);
      var out = {x: new Array(n), y: new Array(n), z: new Array(n)};
      var level = new Array(n);
      for (var i = 0; i < n; i++) {
        var sum = 0;
        ["x", "y", "z"].forEach(function (axis) {
          var d = h.re[axis][i] * c - h.im[axis][i] * s;
          out[axis][i] = h.base[axis][i] + d;
          sum += d * d;
        });
        level[i] = h.peak > 0 ? Math.sqrt(sum) / h.peak : 0;
      }
      frames.push({name: String(k), traces: [h.trace],
                   data: [{type: "mesh3d", x: out.x, y: out.y, z: out.z, intensity: level}]});
    }
    return frames;
  }

  function plot(div, fig) {
    var behaviour = fig.railmodal || {};
    var frames = behaviour.harmonic ? harmonicFrames(behaviour.harmonic) : (fig.frames || []);
    var figure = {data: fig.data, layout: fig.layout || {}, frames: frames,
                  config: Object.assign({}, CONFIG, fig.config || {})};
    var started = window.performance.now();
    return Plotly.newPlot(div, figure).then(function (gd) {
      RM.figures[div.id] = {kind: behaviour.kind || "plot", frames: frames.length,
                            drawMs: Math.round(window.performance.now() - started)};
      if (behaviour.kind === "stabilization") { setupPicking(gd, behaviour); }
      if (behaviour.kind === "animation" && behaviour.loop) { setupLoop(gd, behaviour); }
      return gd;
    });
  }

  // -- looping animations (plotly itself plays the frames once) --------------------------
  function setupLoop(gd, behaviour) {
    var state = {playing: false};
    var ms = behaviour.frame_ms || 60;
    gd.on("plotly_buttonclicked", function (ev) {
      var label = (ev && ev.button && ev.button.label) || "";
      state.playing = label.indexOf("play") >= 0;
    });
    gd.on("plotly_sliderchange", function (ev) {
      if (ev && ev.interaction) { state.playing = false; }
    });
    gd.on("plotly_animated", function () {
      if (!state.playing) { return; }
      window.setTimeout(function () {
        if (!state.playing) { return; }
        Plotly.animate(gd, null, {frame: {duration: ms, redraw: true},
                                  transition: {duration: 0}, mode: "immediate"})
          .catch(function (error) {
            // plotly rejects (without a reason) when pause or the slider interrupts a cycle
            if (error !== undefined) { report(error); }
          });
      }, 0);
    });
  }

  // -- pole picking ---------------------------------------------------------------------
  function formatValue(value, column) {
    if (value === null || value === undefined) { return "\u2014"; }
    if (typeof value !== "number") { return String(value); }
    var x = column.percent ? value * 100 : value;
    return column.digits ? String(Number(x.toPrecision(column.digits))) : String(x);
  }

  function download(name, mime, text) {
    var a = document.createElement("a");
    a.href = "data:" + mime + ";charset=utf-8," + encodeURIComponent(text);
    a.download = name;
    document.body.appendChild(a);
    a.click();
    a.remove();
  }

  function setupPicking(gd, b) {
    var id = gd.id;
    var panel = document.getElementById(id + "-picked");
    if (!panel) { return; }  // a diagram without its table (not written by railmodal)
    var tbody = panel.querySelector("tbody");
    var poles = b.poles;
    var columns = b.columns || [];
    var picked = (b.preselected || []).slice();
    RM.picked[id] = picked;
    var pickedTrace = -1;
    gd.data.forEach(function (trace, n) {
      if (trace.meta && trace.meta.role === "picked") { pickedTrace = n; }
    });

    function rowOf(i) {
      var row = {pole: i};
      columns.forEach(function (c) { row[c.key] = poles[c.key][i]; });
      row.status = poles.status[i];
      return row;
    }

    function refresh() {
      picked.sort(function (a, c) {
        return (poles.frequency_hz[a] - poles.frequency_hz[c]) || (poles.order[a] - poles.order[c]);
      });
      tbody.textContent = "";
      picked.forEach(function (i, n) {
        var tr = document.createElement("tr");
        var cells = [String(n + 1)];
        columns.forEach(function (c) { cells.push(formatValue(poles[c.key][i], c)); });
        cells.push(poles.status[i]);
        cells.forEach(function (text, k) {
          var td = document.createElement("td");
          td.textContent = text;
          if (k < cells.length - 1) { td.className = "num"; }
          tr.appendChild(td);
        });
        var td = document.createElement("td");
        var button = document.createElement("button");
        button.type = "button";
        button.textContent = "\u00d7";
        button.title = "drop this pole";
        button.addEventListener("click", function () { toggle(i); });
        td.appendChild(button);
        tr.appendChild(td);
        tr.dataset.pole = String(i);
        tbody.appendChild(tr);
      });
      panel.querySelector(".rm-count").textContent = String(picked.length);
      if (pickedTrace >= 0) {
        Plotly.restyle(gd, {x: [picked.map(function (i) { return poles.frequency_hz[i]; })],
                            y: [picked.map(function (i) { return poles.order[i]; })]},
                       [pickedTrace]);
      }
    }

    function toggle(i) {
      var at = picked.indexOf(i);
      if (at >= 0) { picked.splice(at, 1); } else { picked.push(i); }
      refresh();
    }
    RM.handlers[id] = toggle;

    gd.on("plotly_click", function (ev) {
      var points = (ev && ev.points) || [];
      for (var n = 0; n < points.length; n++) {
        var p = points[n];
        if (p.data && p.data.meta && p.data.meta.role === "poles" && p.customdata) {
          toggle(p.customdata[0]);
          return;
        }
      }
    });

    panel.querySelectorAll("button[data-action]").forEach(function (button) {
      button.addEventListener("click", function () {
        var action = button.dataset.action;
        var rows = picked.map(rowOf);
        if (action === "clear") { picked.length = 0; refresh(); return; }
        if (action === "json") {
          download("picked_poles.json", "application/json",
                   JSON.stringify({picked_poles: rows}, null, 2));
          return;
        }
        var keys = ["pole"].concat(columns.map(function (c) { return c.key; }), ["status"]);
        var lines = [keys.join(",")];
        rows.forEach(function (r) {
          lines.push(keys.map(function (k) {
            var v = r[k];
            return v === null || v === undefined ? "" : String(v).replace(/[,\n"]/g, " ");
          }).join(","));
        });
        download("picked_poles.csv", "text/csv", lines.join("\n") + "\n");
      });
    });
    refresh();
  }

  RM.togglePole = function (figureId, index) { RM.handlers[figureId](index); };
  RM.pickedRows = function (figureId) {
    var rows = [];
    var panel = document.getElementById(figureId + "-picked");
    panel.querySelectorAll("tbody tr").forEach(function (tr) {
      rows.push(Array.prototype.map.call(tr.cells, function (td) { return td.textContent; }));
    });
    return rows;
  };

  // -- galleries: several figures, one shown at a time ----------------------------------
  function setupGallery(div) {
    var select = div.parentNode.querySelector("select");
    function show() {
      Plotly.purge(div);
      return plot(div, readSpec(select.value));
    }
    select.addEventListener("change", function () {
      show().catch(report);
    });
    return show();
  }

  // -- sortable tables ------------------------------------------------------------------
  function setupSorting(tableEl) {
    var heads = tableEl.querySelectorAll("thead th");
    heads.forEach(function (th, column) {
      th.addEventListener("click", function () {
        var order = th.dataset.sort === "asc" ? "desc" : "asc";
        heads.forEach(function (h) { delete h.dataset.sort; });
        th.dataset.sort = order;
        var body = tableEl.tBodies[0];
        var rows = Array.prototype.slice.call(body.rows);
        rows.sort(function (a, c) {
          var x = a.cells[column], y = c.cells[column];
          var vx = x && x.dataset.value !== undefined ? parseFloat(x.dataset.value) : NaN;
          var vy = y && y.dataset.value !== undefined ? parseFloat(y.dataset.value) : NaN;
          var r = (!isNaN(vx) && !isNaN(vy)) ? vx - vy :
            String(x ? x.textContent : "").localeCompare(String(y ? y.textContent : ""));
          return order === "asc" ? r : -r;
        });
        rows.forEach(function (row) { body.appendChild(row); });
      });
    });
  }

  function report(error) {
    RM.errors.push(String(error && error.message ? error.message : error));
    if (window.console) { console.error(error); }
  }

  // -- drawing: figures near the viewport first, the others when scrolled to -------------
  var pending = [];        // [div, draw function] not drawn yet
  var drawing = {};        // div id -> promise

  function draw(div) {
    if (!drawing[div.id]) {
      drawing[div.id] = (div.dataset.gallery ? setupGallery(div)
                         : plot(div, readSpec(div.dataset.spec))).catch(report);
      pending = pending.filter(function (d) { return d !== div; });
    }
    return drawing[div.id];
  }

  function nearViewport(div, margin) {
    var box = div.getBoundingClientRect();
    return box.bottom >= -margin && box.top <= window.innerHeight + margin;
  }

  RM.drawAll = function () {
    return Promise.all(pending.slice().map(draw)).then(function () {
      return Promise.all(Object.keys(drawing).map(function (k) { return drawing[k]; }));
    }).then(function () { return Object.keys(RM.figures).length; });
  };

  function start() {
    document.querySelectorAll("table.sortable").forEach(setupSorting);
    pending = Array.prototype.slice.call(document.querySelectorAll("div.rm-plot"));
    var first = pending.filter(function (div) { return nearViewport(div, 400); });
    if ("IntersectionObserver" in window) {
      var observer = new IntersectionObserver(function (entries) {
        entries.forEach(function (entry) {
          if (entry.isIntersecting) { observer.unobserve(entry.target); draw(entry.target); }
        });
      }, {rootMargin: "600px 0px"});
      pending.forEach(function (div) { observer.observe(div); });
    } else {
      first = pending.slice();
    }
    window.addEventListener("beforeprint", function () { RM.drawAll(); });
    Promise.all(first.map(draw)).then(function () {
      RM.ready = true;
      document.body.dataset.ready = "1";
    });
  }

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", start);
  } else {
    start();
  }
})();
"""
