"""``report.html``: one self-contained page (inline CSS, JS and SVG; nothing fetched).

Sections: the fleet in figures, the distributions of |a_y| / a_lift per trailer and turn
direction, near misses per 1,000 km, a sortable table of every drive, and the timelines of
the drives that came closest to liftoff.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from typing import Any

from liftoff_warning.fleet import metrics
from liftoff_warning.fleet.aggregate import FleetSummary

LEVEL_COLORS = {
    -1: "#c8c8c8",  # UNAVAILABLE
    0: "",
    1: "#ffe08a",  # ADVISORY
    2: "#ffb061",  # WARNING
    3: "#ff6b6b",  # CRITICAL
}

CSS = """
body{font:14px/1.4 system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:24px;
color:#1d2330;background:#fff}
h1{font-size:24px;margin:0 0 4px}h2{font-size:18px;margin:28px 0 8px;border-bottom:1px solid
#dde;padding-bottom:4px}.meta{color:#556;margin:0 0 12px}
.cards{display:flex;flex-wrap:wrap;gap:10px}.card{background:#f3f5fa;border-radius:8px;
padding:10px 14px;min-width:150px}.card b{display:block;font-size:22px}.card span{color:#556}
.grid{display:flex;flex-wrap:wrap;gap:14px}.fig{border:1px solid #e3e6ef;border-radius:6px;
padding:6px}.fig h3{font-size:13px;margin:0 0 4px}
table{border-collapse:collapse;font-size:12px}th,td{padding:3px 6px;border-bottom:1px solid
#eef;text-align:right;white-space:nowrap}th{background:#e9edf6;position:sticky;top:0;
cursor:pointer;user-select:none}th:hover{background:#d7def0}td.s,th.s{text-align:left}
tr.err td{background:#fff1f1}.scroll{max-height:640px;overflow:auto;border:1px solid #e3e6ef}
th.asc::after{content:' \\25B2'}th.desc::after{content:' \\25BC'}
.legend span{display:inline-block;width:12px;height:12px;margin:0 4px 0 12px;vertical-align:
middle}.note{color:#556;font-size:12px;max-width:980px}
.errs{font-size:12px;color:#8a1f1f;max-height:180px;overflow:auto}
"""

JS = """
function sortTable(th){
  var table=th.closest('table'),tb=table.tBodies[0],i=Array.prototype.indexOf.call(
    th.parentNode.children,th),asc=!th.classList.contains('asc');
  Array.prototype.forEach.call(th.parentNode.children,function(h){h.classList.remove('asc',
    'desc')});
  th.classList.add(asc?'asc':'desc');
  var rows=Array.prototype.slice.call(tb.rows);
  rows.sort(function(a,b){
    var x=a.cells[i].getAttribute('data-v'),y=b.cells[i].getAttribute('data-v');
    var nx=parseFloat(x),ny=parseFloat(y),ex=(x===''||isNaN(nx)),ey=(y===''||isNaN(ny));
    var r;
    if(!ex&&!ey){r=nx-ny;}else if(ex&&ey){r=a.cells[i].textContent.localeCompare(
      b.cells[i].textContent);}else{return ex?1:-1;}
    return asc?r:-r;});
  rows.forEach(function(r){tb.appendChild(r);});
}
document.addEventListener('click',function(e){var t=e.target;
  if(t.tagName==='TH'&&t.closest('table.sortable'))sortTable(t);});
"""

#: Columns of the drive table: (row key, header, format, numeric).
TABLE_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("file", "drive", "s"),
    ("trailer", "trailer", "s"),
    ("direction", "turn", "s"),
    ("duration_s", "duration s", ".1f"),
    ("distance_km", "km", ".2f"),
    ("first_advisory_s", "ADVISORY at s", ".2f"),
    ("first_warning_s", "WARNING at s", ".2f"),
    ("first_critical_s", "CRITICAL at s", ".2f"),
    ("truth_liftoff_s", "truth liftoff s", ".2f"),
    ("warning_lead_s", "WARNING lead s", ".2f"),
    ("critical_lead_s", "CRITICAL lead s", ".2f"),
    ("max_lat_accel_ratio", "max a/a_lift", ".3f"),
    ("max_speed_ratio", "max v/v_lift", ".3f"),
    ("max_roll_ratio", "max roll ratio", ".3f"),
    ("near_miss_episodes", "near misses", "d"),
    ("time_warning_s", "WARNING s", ".1f"),
    ("time_critical_s", "CRITICAL s", ".1f"),
    ("time_unavailable_s", "UNAVAIL. s", ".1f"),
    ("inputs_rejected", "rejected", "d"),
    ("error", "error", "s"),
)


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _fmt(v: Any, fmt: str) -> tuple[str, str]:
    """(text, sort value)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ("never" if fmt != "s" else "", "") if fmt != "s" else ("", "")
    if fmt == "s":
        return str(v), ""
    if fmt == "d":
        return f"{int(v)}", f"{int(v)}"
    return f"{float(v):{fmt}}", repr(float(v))


def _table(rows: Sequence[Mapping[str, Any]]) -> str:
    head = "".join(
        f'<th class="{"s" if f == "s" else ""}">{_e(h)}</th>' for _, h, f in TABLE_COLUMNS
    )
    body = []
    for r in rows:
        cells = []
        for key, _, f in TABLE_COLUMNS:
            text, sv = _fmt(r.get(key), f)
            if f != "s" and r.get(key) is None:
                text = (
                    "-"
                    if key in ("warning_lead_s", "critical_lead_s", "truth_liftoff_s")
                    else ("never" if key.startswith("first_") else "-")
                )
            cls = ' class="s"' if f == "s" else ""
            title = f' title="{_e(r.get("path"))}"' if key == "file" else ""
            cells.append(f'<td{cls} data-v="{_e(sv)}"{title}>{_e(text)}</td>')
        err = ' class="err"' if r.get("error") else ""
        body.append(f'<tr{err} data-file="{_e(r.get("file"))}">{"".join(cells)}</tr>')
    return (
        '<div class="scroll"><table class="sortable" id="drives"><thead><tr>'
        + head
        + "</tr></thead><tbody>"
        + "\n".join(body)
        + "</tbody></table></div>"
    )


def _hist_svg(
    secs: Sequence[float], marks: Sequence[tuple[float, str]], w: int = 420, h: int = 210
) -> str:
    """Bars of seconds per |a_y|/a_lift bin, log scale, with threshold marks."""
    edges = metrics.RATIO_EDGES
    left, right, top, bot = 44, 10, 10, 30
    pw, ph = w - left - right, h - top - bot
    xmax = edges[-1] + 0.05
    total = sum(secs)
    pos = [s for s in secs if s > 0]
    lo = 10 ** math.floor(math.log10(min(pos))) if pos else 0.01
    hi = 10 ** math.ceil(math.log10(max(pos))) if pos else 1.0
    if hi <= lo:
        hi = lo * 10

    def x(v: float) -> float:
        return left + pw * v / xmax

    def y(v: float) -> float:
        return top + ph * (
            1 - (math.log10(max(v, lo)) - math.log10(lo)) / (math.log10(hi) - math.log10(lo))
        )

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
        f'viewBox="0 0 {w} {h}" role="img">'
    ]
    parts.append(
        f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="#fafbfe" stroke="#ccd"/>'
    )
    dec = lo
    while dec <= hi * 1.0001:
        yy = y(dec)
        parts.append(
            f'<line x1="{left}" x2="{left + pw}" y1="{yy:.1f}" y2="{yy:.1f}" stroke="#e4e7f0"/>'
        )
        parts.append(
            f'<text x="{left - 4}" y="{yy + 4:.1f}" font-size="10" text-anchor="end">{dec:g}</text>'
        )
        dec *= 10
    for b, s in enumerate(secs):
        if s <= 0:
            continue
        x0 = x(edges[b])
        x1 = x(edges[b + 1]) if b + 1 < len(edges) else x(xmax)
        color = "#4a78c2" if edges[b] < metrics.NEAR_MISS_RATIO else "#d9534f"
        frac = s / total if total else 0.0
        parts.append(
            f'<rect x="{x0 + 0.5:.1f}" y="{y(s):.1f}" width="{max(x1 - x0 - 1, 1):.1f}" '
            f'height="{top + ph - y(s):.1f}" fill="{color}"><title>{edges[b]:.2f}-'
            f"{edges[b + 1] if b + 1 < len(edges) else math.inf:.2f}: {s:.1f} s "
            f"({frac:.2%})</title></rect>"
        )
    for j, (v, label) in enumerate(marks):
        xx = x(v)
        parts.append(
            f'<line x1="{xx:.1f}" x2="{xx:.1f}" y1="{top}" y2="{top + ph}" '
            'stroke="#333" stroke-dasharray="3,3"/>'
        )
        parts.append(
            f'<text x="{xx + 2:.1f}" y="{top + 10 + 10 * (j % 3)}" font-size="9">{_e(label)}</text>'
        )
    for v in (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5):
        parts.append(
            f'<text x="{x(v):.1f}" y="{h - 14}" font-size="10" text-anchor="middle">{v:g}</text>'
        )
    parts.append(
        f'<text x="{left + pw / 2:.1f}" y="{h - 2}" font-size="10" '
        'text-anchor="middle">|lateral accel| / liftoff lateral accel (last bin: 1.5 and up)</text>'
    )
    parts.append(
        f'<text x="10" y="{top + ph / 2:.1f}" font-size="10" text-anchor="middle" '
        f'transform="rotate(-90 10 {top + ph / 2:.1f})">seconds (log)</text>'
    )
    parts.append("</svg>")
    return "".join(parts)


def _timeline_svg(row: Mapping[str, Any], w: int = 570, h: int = 150) -> str:
    tl = row["timeline"]
    t = tl["t_s"]
    left, right, top, bot = 36, 8, 8, 22
    pw, ph = w - left - right, h - top - bot
    tmax = max(t[-1] if t else 1.0, 1e-6)
    vals = [v for v in tl["ratio"] + tl["roll_ratio"] if v is not None]
    ymax = max(1.2, min(max(vals) if vals else 1.2, 3.0) * 1.05)

    def x(v: float) -> float:
        return left + pw * v / tmax

    def y(v: float) -> float:
        return top + ph * (1 - min(max(v, 0.0), ymax) / ymax)

    p = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
        f'viewBox="0 0 {w} {h}" role="img">'
    ]
    p.append(f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="#fff" stroke="#ccd"/>')
    # level bands
    for i, lv in enumerate(tl["level"]):
        color = LEVEL_COLORS.get(int(lv), "")
        if not color:
            continue
        x0 = x(t[i])
        x1 = x(t[i + 1]) if i + 1 < len(t) else x(tmax)
        p.append(
            f'<rect x="{x0:.1f}" y="{top}" width="{max(x1 - x0, 0.6):.1f}" height="{ph}" '
            f'fill="{color}" opacity="0.55"/>'
        )
    for v, dash in ((metrics.NEAR_MISS_RATIO, "4,3"), (1.0, "")):
        p.append(
            f'<line x1="{left}" x2="{left + pw}" y1="{y(v):.1f}" y2="{y(v):.1f}" '
            f'stroke="#a33" stroke-width="0.8" stroke-dasharray="{dash}"/>'
        )
    for key, color in (("ratio", "#1f4fa8"), ("roll_ratio", "#2a9d5c")):
        segs: list[str] = []
        cur: list[str] = []
        for ti, v in zip(t, tl[key], strict=True):
            if v is None:
                if len(cur) > 1:
                    segs.append(" ".join(cur))
                cur = []
                continue
            cur.append(f"{x(ti):.1f},{y(v):.1f}")
        if len(cur) > 1:
            segs.append(" ".join(cur))
        for s in segs:
            p.append(f'<polyline points="{s}" fill="none" stroke="{color}" stroke-width="1.3"/>')
    if row.get("truth_liftoff_s") is not None:
        xx = x(float(row["truth_liftoff_s"]))
        p.append(
            f'<line x1="{xx:.1f}" x2="{xx:.1f}" y1="{top}" y2="{top + ph}" stroke="#000" '
            'stroke-width="1.5"/>'
        )
        p.append(f'<text x="{xx + 3:.1f}" y="{top + 11}" font-size="10">truth liftoff</text>')
    for v in (0.0, 0.5, 1.0):
        p.append(
            f'<text x="{left - 4}" y="{y(v) + 3:.1f}" font-size="10" text-anchor="end">{v:g}</text>'
        )
    step = _nice_step(tmax)
    k = 0.0
    while k <= tmax + 1e-9:
        p.append(
            f'<text x="{x(k):.1f}" y="{h - 8}" font-size="10" text-anchor="middle">{k:g}</text>'
        )
        k += step
    p.append(f'<text x="{left + pw}" y="{h - 8}" font-size="10" text-anchor="end">s</text>')
    p.append("</svg>")
    return "".join(p)


def _nice_step(span: float) -> float:
    raw = span / 8
    mag = 10 ** math.floor(math.log10(raw)) if raw > 0 else 1.0
    for m in (1, 2, 5, 10):
        if raw <= m * mag:
            return m * mag
    return 10 * mag


def render(summary: FleetSummary) -> str:
    """The report page as one string."""
    rows = summary.rows
    st = summary.settings
    params = st.get("params", {})
    km = sum(float(r.get("distance_km") or 0.0) for r in rows)
    fleet_nm = summary.near_miss.get("fleet", {})
    warned = sum(1 for r in rows if r.get("first_warning_s") is not None)
    lifted = [r for r in rows if r.get("truth_liftoff_s") is not None]
    leads = [r["warning_lead_s"] for r in lifted if r.get("warning_lead_s") is not None]
    missed = sum(1 for r in lifted if r.get("warning_lead_s") is None)

    def card(v: str, label: str) -> str:
        return f'<div class="card"><b>{_e(v)}</b><span>{_e(label)}</span></div>'

    per = fleet_nm.get("per_1000_km", math.nan)
    cards = [
        card(f"{len(rows)}", "drives"),
        card(f"{summary.errors}", "drives with errors"),
        card(f"{km:,.1f}", "km driven"),
        card(f"{per:.1f}" if math.isfinite(per) else "n/a", "near misses / 1,000 km"),
        card(f"{warned}", "drives with a WARNING"),
        card(f"{len(lifted)}", "drives with a truth liftoff"),
        card(f"{min(leads):.2f} s" if leads else "n/a", "shortest WARNING lead"),
        card(f"{missed}", "liftoffs without an open WARNING"),
    ]
    marks: list[tuple[float, str]] = []
    for lvl, short in (("advisory", "A"), ("warning", "W"), ("critical", "C")):
        s = params.get(f"{lvl}_speed_ratio")
        if isinstance(s, int | float):
            marks.append((float(s) ** 2, short))
    marks.append((metrics.NEAR_MISS_RATIO, "near miss"))
    marks.append((1.0, "liftoff"))
    figs = []
    for (trailer, d), secs in sorted(summary.hist.items()):
        total = sum(secs)
        figs.append(
            f'<div class="fig"><h3>{_e(trailer)}, {_e(d)} turns: {total:.0f} s in turns</h3>'
            + _hist_svg(secs, marks)
            + "</div>"
        )
    nm_rows = "".join(
        f'<tr><td class="s">{_e(g)}</td><td>{int(v["drives"])}</td><td>{int(v["episodes"])}</td>'
        f"<td>{v['km']:.2f}</td><td>{v['per_1000_km']:.1f}</td></tr>"
        if math.isfinite(v["per_1000_km"])
        else f'<tr><td class="s">{_e(g)}</td><td>{int(v["drives"])}</td>'
        f"<td>{int(v['episodes'])}</td><td>{v['km']:.2f}</td><td>n/a</td></tr>"
        for g, v in summary.near_miss.items()
    )
    tls = []
    for r in summary.closest:
        lead = r.get("warning_lead_s")
        lead_txt = (
            f", WARNING lead {lead:.2f} s"
            if lead is not None
            else (", no WARNING open at liftoff" if r.get("truth_liftoff_s") is not None else "")
        )
        mx = r.get("max_lat_accel_ratio")
        tls.append(
            f'<div class="fig" data-file="{_e(r["file"])}"><h3>{_e(r["file"])} '
            f"({_e(r['trailer'])}): max a/a_lift {mx if mx is None else f'{mx:.3f}'}"
            f"{_e(lead_txt)}</h3>{_timeline_svg(r)}</div>"
        )
    legend = (
        '<p class="legend">'
        '<span style="background:#1f4fa8"></span>|a_y| / a_lift'
        '<span style="background:#2a9d5c"></span>roll / liftoff roll'
        f'<span style="background:{LEVEL_COLORS[1]}"></span>ADVISORY'
        f'<span style="background:{LEVEL_COLORS[2]}"></span>WARNING'
        f'<span style="background:{LEVEL_COLORS[3]}"></span>CRITICAL'
        f'<span style="background:{LEVEL_COLORS[-1]}"></span>UNAVAILABLE'
        "; dashed: near miss (0.8), solid red: liftoff (1.0); black: truth liftoff</p>"
    )
    changed = {k: v for k, v in params.items() if st.get("defaults", {}).get(k) != v}
    meta = (
        f"model {st.get('model_version', '?')}, heartbeat {st.get('heartbeat_period_s', '?')} s"
        + (
            ", parameters: " + ", ".join(f"{k}={v:g}" for k, v in changed.items())
            if changed
            else ", default monitor parameters"
        )
        + f"; generated by liftoff-fleet from {len(rows)} drives"
    )
    errs = [r for r in rows if r.get("error")]
    errors_html = ""
    if errs:
        items = "".join(
            f'<li data-file="{_e(r["file"])}"><b>{_e(r["file"])}</b>: {_e(r["error"])}</li>'
            for r in errs[:200]
        )
        more = (
            f"<li>... and {len(errs) - 200} more (drives.parquet)</li>" if len(errs) > 200 else ""
        )
        errors_html = (
            f'<section id="errors"><h2>{len(errs)} drives with errors</h2><p class="note">'
            "A corrupt drive still counts what was read before the fault.</p>"
            f'<ul class="errs">{items}{more}</ul></section>'
        )
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>Trailer liftoff fleet report</title><style>{CSS}</style></head>
<body>
<h1>Trailer liftoff: fleet report</h1>
<p class="meta">{_e(meta)}</p>
<section id="figures"><div class="cards">{"".join(cards)}</div></section>
{errors_html}
<section id="distributions"><h2>|lateral acceleration| / liftoff lateral acceleration</h2>
<p class="note">Time spent in each bin of |a_y| / a_lift, valid evaluations in turns only,
per trailer and turn direction. At a fixed curvature the lateral acceleration goes with speed
squared, so the ratio is the monitor's speed ratio squared. Marks: the ADVISORY (A), WARNING
(W) and CRITICAL (C) speed-ratio thresholds squared, near miss at 0.8, liftoff at 1.0; red
bars are near-miss territory.</p>
<div class="grid">{"".join(figs) or "<p>no turning time in any drive</p>"}</div></section>
<section id="near-misses"><h2>Near misses per 1,000 km</h2>
<p class="note">A near miss is an episode with |a_y| &gt;= 0.8 a_lift (speed ratio &gt;=
sqrt(0.8) = 0.894); episodes less than 1 s apart count once. Distance: the monitor's speed
integrated over the evaluation stamps.</p>
<table><thead><tr><th class="s">group</th><th>drives</th><th>episodes</th><th>km</th>
<th>per 1,000 km</th></tr></thead><tbody>{nm_rows}</tbody></table></section>
<section id="fleet"><h2>Every drive</h2>
<p class="note">Click a column to sort. Times are seconds from the drive's first stamp (as
<code>liftoff-replay --json</code>). Lead = truth liftoff minus the start of the WARNING (or
CRITICAL) interval still open at the liftoff; "-" = no truth liftoff or none open.</p>
{_table(rows)}</section>
<section id="timelines"><h2>The {len(summary.closest)} drives closest to liftoff</h2>
{legend}<div class="grid">{"".join(tls)}</div></section>
<script>{JS}</script>
</body></html>
"""
