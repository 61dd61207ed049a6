// index.html's one script (terra.batch.index): click a header to sort by it; again to
// reverse. A column whose non-empty cells are all numbers sorts numerically, empty
// cells last.
document.querySelectorAll("table.sortable").forEach(function (table) {
  var heads = table.tHead.rows[0].cells, body = table.tBodies[0];
  Array.prototype.forEach.call(heads, function (th, col) {
    th.addEventListener("click", function () {
      var asc = th.getAttribute("aria-sort") !== "ascending";
      Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", asc ? "ascending" : "descending");
      var rows = Array.prototype.slice.call(body.rows);
      var key = function (r) {   // a row with spanned cells sorts last
        var c = r.cells.length === heads.length ? r.cells[col] : null;
        if (!c) { return ""; }
        return c.dataset.sort !== undefined ? c.dataset.sort : c.textContent.trim(); };
      var numeric = rows.every(function (r) { var k = key(r); return k === "" || isFinite(k); });
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        if (x === "" || y === "") { return (x === "") - (y === ""); }
        var d = numeric ? x - y : x.localeCompare(y, undefined, {numeric: true});
        return asc ? d : -d;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
