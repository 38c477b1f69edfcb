"""``DIR/report/index.html``: a static page a person opens in a browser.

- a table of the bodies, sortable by any column (a click on its header;
  ``index.html#sort=stature,desc`` opens it sorted):
  front and side thumbnails, status, stature and the key measurements (mm),
  run time and peak memory, the confidence flags (points missing or
  estimated, the lowest landmark confidence);
- histograms (matplotlib) of the key measurements and of the run time;
- the failures grouped by reason (status, exit code, message with its
  numbers blanked).

Lengths are shown in millimetres whatever the input's units (a batch may mix
scanners): stature and every measurement named like a length (``_girth``,
``_length``, ``_height``, ``_breadth``, ``_depth``, ``_width``, before an
optional ``_left``/``_right``); ``_area`` in m², ``_volume`` in litres;
other measurements as body.json gives them. The key measurements are
stature and up to seven more: those of :data:`PREFERRED` that the batch has
(or their ``_left`` one), then others by name.
"""

from __future__ import annotations

import html
import io
import json
import re
from collections import defaultdict
from pathlib import Path

from ..frame import UNITS_PER_METRE
from .results import flatten_measurements

__all__ = ["REPORT_DIR", "PREFERRED", "LENGTH_SUFFIXES", "thumb_path", "key_measurements",
           "failure_groups", "write_report"]

REPORT_DIR = "report"

#: Measurements shown first when a batch has them (a tailor's first asks).
PREFERRED = ("chest_girth", "waist_girth", "hip_girth", "crotch_height", "arm_length",
             "shoulder_breadth", "neck_girth", "thigh_girth")

#: Names that are lengths, converted to mm in the report.
LENGTH_SUFFIXES = ("_girth", "_length", "_height", "_breadth", "_depth", "_width")

_KEYS = 8


def thumb_path(out, stem: str, view: str) -> Path:
    """Where a body's thumbnail lives: ``DIR/report/thumbs/<stem>_<view>.png``."""
    return Path(out) / REPORT_DIR / "thumbs" / f"{stem}_{view}.png"


def _base(name: str) -> str:
    for side in ("_left", "_right"):
        if name.endswith(side):
            return name[:-len(side)]
    return name


def _is_length(name: str) -> bool:
    return name == "stature" or _base(name).endswith(LENGTH_SUFFIXES)


def _unit_of(name: str) -> tuple[str, int, float]:
    """(shown unit, power of the input's length unit, factor from the
    metre-based value)."""
    b = _base(name)
    if _is_length(name):
        return "mm", 1, 1000.0
    if b.endswith("_area"):
        return "m²", 2, 1.0
    if b.endswith("_volume"):
        return "L", 3, 1000.0
    return "", 0, 1.0


def _shown(doc: dict) -> dict:
    """A body's measurements in the report's units (module docstring)."""
    per_m = UNITS_PER_METRE.get(doc.get("units", "m"), 1.0)
    out = {}
    for k, v in flatten_measurements(doc.get("measurements")).items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            _, power, factor = _unit_of(k)
            out[k] = float(v) / per_m ** power * factor
    return out


def key_measurements(docs) -> list[str]:
    """Stature, then :data:`PREFERRED` present (or their ``_left``), then
    others by name (8 in all)."""
    names = set()
    for d in docs:
        names |= set(_shown(d))
    keys = [n for n in ("stature",) if n in names]
    for p in PREFERRED:
        hit = next((n for n in (p, f"{p}_left") if n in names), None)
        if hit:
            keys.append(hit)
    keys += sorted(names - set(keys))
    return keys[:_KEYS]


def failure_groups(rows) -> list[tuple[str, int, str, list[str]]]:
    """(status, exit code, reason, stems) of the bodies that did not succeed,
    largest group first; the reason is the message with numbers as '#'."""
    groups = defaultdict(list)
    for r in rows:
        if r.status != "ok":
            reason = re.sub(r"\d+(\.\d+)?", "#", r.message) or "(no message)"
            groups[(r.status, r.exit_code, reason)].append(r.stem)
    return sorted(((s, c, m, sorted(v)) for (s, c, m), v in groups.items()),
                  key=lambda g: (-len(g[3]), g[1], g[2]))


def _histogram(values, title: str, unit: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.6, 2.4), dpi=100)
    ax = fig.add_subplot()
    ax.hist(values, bins=min(20, max(5, len(values) // 2)), color="#4a7ab5", edgecolor="white")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(unit, fontsize=8)
    ax.set_ylabel("bodies", fontsize=8)
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


_STYLE = """
body{font:14px system-ui,sans-serif;margin:1.5em;color:#222}
h1{font-size:1.4em} h2{font-size:1.15em;margin-top:1.6em}
table{border-collapse:collapse} th,td{border:1px solid #ccc;padding:3px 6px;text-align:right}
th{background:#eef;cursor:pointer;position:sticky;top:0;max-width:7em;font-size:12px} th.sorted{background:#cce}
td.l,th.l{text-align:left} tr.failed td{background:#fee} tr.timeout td,tr.died td{background:#fec}
img.t{height:130px;display:block} .plots img{margin:4px;border:1px solid #ddd}
.flag{color:#b00;font-weight:bold} td.msg{min-width:22em;max-width:36em;font-size:12px} .small{color:#666;font-size:12px}
"""

_SCRIPT = """
document.querySelectorAll('table.sortable').forEach(function(t){
  t.querySelectorAll('th').forEach(function(th,i){
    th.addEventListener('click',function(){
      var body=t.tBodies[0], rows=Array.from(body.rows);
      var dir=th.dataset.dir==='asc'?-1:1; th.dataset.dir=dir===1?'asc':'desc';
      t.querySelectorAll('th').forEach(function(h){h.classList.remove('sorted')});
      th.classList.add('sorted');
      rows.sort(function(a,b){
        var x=a.cells[i].dataset.v, y=b.cells[i].dataset.v;
        var fx=parseFloat(x), fy=parseFloat(y);
        if(!isNaN(fx)&&!isNaN(fy)) return dir*(fx-fy);
        if(isNaN(fx)!==isNaN(fy)) return isNaN(fx)?1:-1;
        return dir*String(x).localeCompare(String(y));
      });
      rows.forEach(function(r){body.appendChild(r)});
    });
  });
});
// index.html#sort=NAME[,desc]: open sorted by the column whose header starts with NAME
(function(){
  var m=/^#sort=([^,]+)(,desc)?$/.exec(decodeURIComponent(location.hash)); if(!m) return;
  var th=Array.from(document.querySelectorAll('#bodies th')).find(function(h){
    return h.textContent.indexOf(m[1].replace(/_/g,' '))===0});
  if(th){th.click(); if(m[2]) th.click();}
})();
"""


def _cell(value, text=None, cls="") -> str:
    v = "" if value is None else value
    shown = html.escape(str(v if text is None else text))
    c = f' class="{cls}"' if cls else ""
    return f'<td{c} data-v="{html.escape(str(v))}">{shown}</td>'


def write_report(out, rows) -> Path:
    """Write ``out/report/index.html`` (with its plots; the thumbnails are
    :func:`thumb_path`'s, made by the batch) from the manifest rows.

    Parameters
    ----------
    out : path
        The batch folder.
    rows : sequence of o3dbody.batch.manifest.Row
        One per body, in table order.

    Returns
    -------
    Path
        index.html.
    """
    from ..io.bundle import atomic_write

    out = Path(out)
    rep = out / REPORT_DIR
    (rep / "plots").mkdir(parents=True, exist_ok=True)
    docs = {}
    for r in rows:
        if r.status == "ok":
            try:
                docs[r.stem] = json.loads((out / r.stem / "body.json").read_text())
            except (OSError, ValueError):
                pass
    mm = {s: _shown(d) for s, d in docs.items()}
    keys = key_measurements(docs.values())

    plots = []
    for k in keys:
        vals = [m[k] for m in mm.values() if k in m]
        if vals:
            plots.append((f"{k}.png", _histogram(vals, k, _unit_of(k)[0])))
    secs = [r.seconds for r in rows if r.status == "ok" and r.seconds > 0]
    if secs:
        plots.append(("seconds.png", _histogram(secs, "run time per body", "s")))
    for name, data in plots:
        atomic_write(rep / "plots" / name, lambda tmp, data=data: tmp.write_bytes(data))

    ok = sum(r.status == "ok" for r in rows)
    h = [f"<!doctype html><html><head><meta charset='utf-8'><title>o3dbody batch: {ok}/"
         f"{len(rows)} bodies</title><style>{_STYLE}</style></head><body>",
         f"<h1>o3dbody batch: {ok} of {len(rows)} bodies ok</h1>",
         f"<p class='small'>{html.escape(str(out))} &middot; lengths in mm &middot; click a "
         "column's header to sort by it</p>"]
    head = (["front", "side", "body", "status", "exit"]
            + [(f"{k} ({_unit_of(k)[0]})" if _unit_of(k)[0] else k).replace("_", " ")
               for k in keys]
            + ["seconds", "peak MB", "missing", "estimated", "min conf.", "message"])
    h.append("<h2>Bodies</h2><table class='sortable' id='bodies'><thead><tr>")
    h += [f"<th class='{'l' if c in ('body', 'status', 'message') else ''}'>"
          f"{html.escape(c)}</th>" for c in head]
    h.append("</tr></thead><tbody>")
    for r in rows:
        d = docs.get(r.stem) or {}
        cells = []
        for view in ("front", "side"):
            p = thumb_path(out, r.stem, view)
            img = (f"<img class='t' src='thumbs/{html.escape(p.name)}' alt='{view}'>"
                   if p.is_file() else "")
            cells.append(f"<td data-v=''>{img}</td>")
        link = (f"<a href='../{html.escape(r.stem)}/body.json'>{html.escape(r.stem)}</a>"
                if d else html.escape(r.stem))
        cells.append(f"<td class='l' data-v='{html.escape(r.stem)}'>{link}</td>")
        cells.append(_cell(r.status, cls="l"))
        cells.append(_cell(r.exit_code))
        for k in keys:
            v = mm.get(r.stem, {}).get(k)
            cells.append(_cell(None if v is None else round(v, 1),
                               "" if v is None else f"{v:.1f}"))
        cells.append(_cell(round(r.seconds, 2), f"{r.seconds:.1f}"))
        cells.append(_cell(round(r.peak_mb), f"{r.peak_mb:.0f}"))
        miss, est = d.get("missing") or {}, d.get("estimated") or {}
        conf = [lm.get("confidence") for lm in (d.get("landmarks") or {}).values()
                if isinstance(lm, dict) and isinstance(lm.get("confidence"), (int, float))]
        cells.append(_cell(len(miss) if d else None, cls="flag" if miss else ""))
        cells.append(_cell(len(est) if d else None, cls="flag" if est else ""))
        cells.append(_cell(min(conf) if conf else None))
        note = r.message or "; ".join(sorted(miss)[:4])
        cells.append(_cell(note, cls="l msg"))
        h.append(f"<tr class='{html.escape(r.status)}'>" + "".join(cells) + "</tr>")
    h.append("</tbody></table>")

    h.append("<h2>Distributions</h2><div class='plots'>")
    h += [f"<img src='plots/{html.escape(n)}' alt='{html.escape(n)}'>" for n, _ in plots]
    h.append("</div>")

    groups = failure_groups(rows)
    h.append(f"<h2>Failures ({len(rows) - ok})</h2>")
    if not groups:
        h.append("<p>none</p>")
    else:
        h.append("<table><thead><tr><th class='l'>status</th><th>exit</th><th>bodies</th>"
                 "<th class='l'>reason</th><th class='l'>which</th></tr></thead><tbody>")
        for status, code, reason, stems in groups:
            h.append(f"<tr><td class='l'>{html.escape(status)}</td><td>{code}</td>"
                     f"<td>{len(stems)}</td><td class='l'>{html.escape(reason)}</td>"
                     f"<td class='l'>{html.escape(', '.join(stems))}</td></tr>")
        h.append("</tbody></table>")
    h.append(f"<script>{_SCRIPT}</script></body></html>\n")
    index = rep / "index.html"
    text = "\n".join(h)
    atomic_write(index, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return index
