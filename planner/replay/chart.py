"""A small timeline chart drawn in a replay page (a canvas, plain JavaScript, no library).

``chart_html(chart)`` returns the page fragment for ``chart`` = ``{"t": [s...], "series":
[{"label", "unit", "color", "values": [...]}, ...]}``: the series against time (series in mm on
the left axis, any other unit on the right one), a cursor at the animation's time and the
values there. The page exposes the data as ``window.crawlstanceChart`` and the time the chart
last drew as ``window.crawlstanceChartTime``.
"""

from __future__ import annotations

import json
from typing import Any

from stability.errors import InputError

_FRAGMENT = """<canvas id="crawlstance-chart" width="380" height="150"></canvas>
<script id="crawlstance-chart-data" type="application/json">{data}</script>
<script>
(function () {{
  var data = JSON.parse(document.getElementById("crawlstance-chart-data").textContent);
  window.crawlstanceChart = data;
  var canvas = document.getElementById("crawlstance-chart");
  var ctx = canvas.getContext("2d");
  var W = canvas.width, H = canvas.height, L = 34, R = 34, T = 10, B = 44;
  var t = data.t, n = t.length;
  var tEnd = Math.max(t[n - 1], (window.viewer && window.viewer.animator.duration) || 0);
  var tStart = Math.min(0, t[0]);
  function top(unit) {{
    var m = 0;
    data.series.forEach(function (s) {{
      if ((s.unit === "mm") === (unit === "mm"))
        s.values.forEach(function (v) {{ if (v > m) m = v; }});
    }});
    if (m <= 0) return 1;
    var p = Math.pow(10, Math.floor(Math.log10(m)));
    var steps = [1, 2, 5, 10];
    for (var i = 0; i < steps.length; i++) if (steps[i] * p >= m) return steps[i] * p;
    return 10 * p;
  }}
  var yMm = top("mm"), yOther = top("other");
  function X(tt) {{ return L + (W - L - R) * (tt - tStart) / Math.max(tEnd - tStart, 1e-9); }}
  function Y(v, s) {{ return T + (H - T - B) * (1 - v / (s.unit === "mm" ? yMm : yOther)); }}
  function at(now) {{
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) {{ var mid = (lo + hi) >> 1; if (t[mid] <= now) lo = mid; else hi = mid; }}
    return Math.abs(t[hi] - now) < Math.abs(t[lo] - now) ? hi : lo;
  }}
  function draw(now) {{
    ctx.clearRect(0, 0, W, H);
    ctx.fillStyle = "rgba(0, 0, 0, 0.55)";
    ctx.fillRect(0, 0, W, H);
    ctx.strokeStyle = "rgba(255, 255, 255, 0.35)";
    ctx.strokeRect(L, T, W - L - R, H - T - B);
    ctx.font = "10px sans-serif";
    ctx.fillStyle = "#ddd";
    ctx.textAlign = "right";
    ctx.fillText(yMm + " mm", L - 2, T + 8);
    ctx.fillText("0", L - 2, H - B);
    ctx.textAlign = "left";
    ctx.fillText(yOther + " deg", W - R + 2, T + 8);
    ctx.fillText(tEnd.toFixed(1) + " s", W - R - 24, H - B + 11);
    data.series.forEach(function (s) {{
      ctx.strokeStyle = s.color;
      ctx.lineWidth = 1.2;
      ctx.beginPath();
      for (var i = 0; i < n; i++) {{
        var x = X(t[i]), y = Y(s.values[i], s);
        if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      }}
      ctx.stroke();
    }});
    var x = X(now);
    ctx.strokeStyle = "#fff";
    ctx.beginPath(); ctx.moveTo(x, T); ctx.lineTo(x, H - B); ctx.stroke();
    var k = at(now);
    data.series.forEach(function (s, j) {{
      var max = Math.max.apply(null, s.values), d = s.unit === "mm" ? 1 : 2;
      ctx.fillStyle = s.color;
      ctx.fillText(s.label + " " + s.values[k].toFixed(d) + " " + s.unit + " (max " +
        max.toFixed(d) + ")", 6 + 186 * (j % 2), H - B + 23 + 11 * Math.floor(j / 2));
    }});
    window.crawlstanceChartTime = now;
  }}
  var last = null;
  function loop() {{
    var now = window.viewer ? Math.min(window.viewer.animator.time, tEnd) : 0;
    if (now !== last) {{ draw(now); last = now; }}
    requestAnimationFrame(loop);
  }}
  draw(0);
  loop();
}})();
</script>
"""

CHART_CSS = (
    "#crawlstance-chart { position: absolute; left: 8px; top: 8px; border-radius: 4px; "
    "pointer-events: none; }"
)


def chart_html(chart: dict[str, Any]) -> str:
    """The page fragment (canvas and scripts) of ``chart``; an :class:`InputError` when the
    series do not match the times."""
    t = chart.get("t")
    series = chart.get("series")
    if not isinstance(t, list) or not t or not isinstance(series, list) or not series:
        raise InputError("chart: expected {'t': [...], 'series': [...]} with data")
    for k, s in enumerate(series):
        if len(s.get("values", ())) != len(t):
            got = len(s.get("values", ()))
            raise InputError(f"chart.series[{k}]: {got} values for {len(t)} times")
    payload = json.dumps(chart, separators=(",", ":")).replace("</", "<\\/")
    return _FRAGMENT.format(data=payload)
