// rehabtune report: the evaluations table — sort by any column (click, or Enter/Space on the
// focused header), filter by status, pages of rows. Vanilla JavaScript, no network.
// The view can be set from the URL fragment: #sort=objective (the first objective) or
// #sort=COLUMN, &dir=desc, &status=ok,diverged, &size=100|all, &page=N.
(function () {
  "use strict";
  var root = document.getElementById("evals");
  var src = document.getElementById("evals-data");
  if (!root || !src) return;
  var data = JSON.parse(src.textContent);
  var cols = data.columns, rows = data.rows;
  var statusCol = -1;
  cols.forEach(function (c, i) { if (c.name === "status") statusCol = i; });
  var table = document.getElementById("evals-table");
  var thead = table.tHead, tbody = table.tBodies[0];
  var info = document.getElementById("evals-info");
  var sizeSel = document.getElementById("evals-size");
  var state = { sort: -1, dir: 1, size: 100, page: 0, statuses: null };

  function esc(s) {
    return String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;").replace(/"/g, "&quot;");
  }
  function fmt(v) {
    if (v === null || v === undefined) return "\u2014";
    if (typeof v !== "number") return String(v);
    var a = Math.abs(v);
    if (Number.isInteger(v) && a < 1e15) return String(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(3);
    return String(Number(v.toPrecision(5)));
  }

  // Header: one button per column, so a header is reachable and operable by keyboard.
  var tr = document.createElement("tr");
  cols.forEach(function (c, i) {
    var th = document.createElement("th");
    th.scope = "col";
    th.className = "g-" + c.group;
    th.setAttribute("aria-sort", "none");
    th.title = c.title;
    var b = document.createElement("button");
    b.type = "button";
    // Dotted configuration keys by their last two segments (the full key on hover).
    b.textContent = c.group === "param" ? c.name.split(".").slice(-2).join(".") : c.name;
    b.dataset.col = String(i);
    b.addEventListener("click", function () { sortBy(i); });
    th.appendChild(b);
    tr.appendChild(th);
  });
  thead.appendChild(tr);

  // Status filter: one checkbox per status present, with its count.
  var counts = {};
  rows.forEach(function (r) { var s = statusCol >= 0 ? r[statusCol] : "ok"; counts[s] = (counts[s] || 0) + 1; });
  var fs = document.getElementById("evals-status");
  Object.keys(counts).sort().forEach(function (s) {
    var l = document.createElement("label");
    var cb = document.createElement("input");
    cb.type = "checkbox"; cb.checked = true; cb.value = s;
    cb.addEventListener("change", function () { readFilter(); state.page = 0; render(); });
    l.appendChild(cb);
    l.appendChild(document.createTextNode(" " + s + " (" + counts[s] + ") "));
    fs.appendChild(l);
  });
  function readFilter() {
    var on = {};
    fs.querySelectorAll("input").forEach(function (cb) { if (cb.checked) on[cb.value] = true; });
    state.statuses = on;
  }
  readFilter();

  function sortBy(i) {
    if (state.sort === i) state.dir = -state.dir; else { state.sort = i; state.dir = 1; }
    state.page = 0;
    render();
  }
  function compare(a, b) {
    var x = rows[a][state.sort], y = rows[b][state.sort];
    var xn = x === null || x === undefined || (typeof x === "number" && isNaN(x));
    var yn = y === null || y === undefined || (typeof y === "number" && isNaN(y));
    if (xn || yn) return xn === yn ? a - b : (xn ? 1 : -1); // missing values last
    var c = typeof x === "number" && typeof y === "number" ? x - y : String(x).localeCompare(String(y));
    return c !== 0 ? c * state.dir : a - b; // ties in file (id) order
  }

  function render() {
    var idx = [];
    for (var i = 0; i < rows.length; i++) {
      var s = statusCol >= 0 ? rows[i][statusCol] : "ok";
      if (state.statuses[s]) idx.push(i);
    }
    if (state.sort >= 0) idx.sort(compare);
    var size = state.size > 0 ? state.size : idx.length || 1;
    var pages = Math.max(1, Math.ceil(idx.length / size));
    state.page = Math.min(Math.max(0, state.page), pages - 1);
    var from = state.page * size, to = Math.min(idx.length, from + size);
    var html = [];
    for (var k = from; k < to; k++) {
      var r = rows[idx[k]];
      var best = data.best !== null && r[0] === data.best;
      html.push(best ? '<tr class="best">' : "<tr>");
      for (var j = 0; j < cols.length; j++) {
        var v = r[j], c = cols[j];
        if (c.kind === "num") {
          html.push('<td class="num" title="' + (v === null ? "missing" : esc(String(v))) + '">' + esc(fmt(v)) + "</td>");
        } else if (c.name === "status") {
          html.push('<td class="st-' + esc(v) + '">' + esc(v) + "</td>");
        } else {
          html.push('<td class="' + (c.name === "message" ? "msg" : "") + '">' + esc(v === null ? "" : v) + "</td>");
        }
      }
      html.push("</tr>");
    }
    tbody.innerHTML = html.join("");
    thead.querySelectorAll("th").forEach(function (th, j) {
      th.setAttribute("aria-sort", j !== state.sort ? "none" : state.dir > 0 ? "ascending" : "descending");
    });
    info.textContent = idx.length === 0 ? "no evaluation matches the filter"
      : "rows " + (from + 1) + "\u2013" + to + " of " + idx.length + " shown (" + rows.length + " evaluations), page " + (state.page + 1) + " of " + pages;
    document.getElementById("evals-prev").disabled = state.page === 0;
    document.getElementById("evals-next").disabled = state.page >= pages - 1;
    root.dataset.shown = String(to - from);
  }

  document.getElementById("evals-prev").addEventListener("click", function () { state.page--; render(); });
  document.getElementById("evals-next").addEventListener("click", function () { state.page++; render(); });
  sizeSel.addEventListener("change", function () {
    state.size = sizeSel.value === "all" ? 0 : parseInt(sizeSel.value, 10);
    state.page = 0;
    render();
  });

  function applyHash() {
    var h = {};
    location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("=");
      if (p[0]) h[decodeURIComponent(p[0])] = decodeURIComponent(p.slice(1).join("="));
    });
    if (h.sort !== undefined) {
      var i = -1;
      cols.forEach(function (c, j) { if (c.name === h.sort) i = j; });
      if (i < 0 && h.sort === "objective" && data.objective !== null) i = data.objective;
      if (i >= 0) { state.sort = i; state.dir = h.dir === "desc" ? -1 : 1; }
    }
    if (h.status !== undefined) {
      var want = {};
      h.status.split(",").forEach(function (s) { want[s] = true; });
      fs.querySelectorAll("input").forEach(function (cb) { cb.checked = !!want[cb.value]; });
      readFilter();
    }
    if (h.size !== undefined) {
      state.size = h.size === "all" ? 0 : Math.max(1, parseInt(h.size, 10) || 100);
      sizeSel.value = h.size === "all" ? "all" : String(state.size);
    }
    state.page = h.page !== undefined ? (parseInt(h.page, 10) || 1) - 1 : 0;
    render();
  }
  window.addEventListener("hashchange", applyHash);
  applyHash();
})();
