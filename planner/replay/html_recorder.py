"""A meshcat window that needs no server: it records the scene and writes one HTML file.

``meshcat.Visualizer(window=HtmlRecorder())`` sends every command here instead of to a ZeroMQ
server. The recorder keeps meshcat's own scene tree (``meshcat.servers.tree``) in-process, with
the same bookkeeping as meshcat's server (a later ``set_object`` on a path replaces the object
and its properties, ``delete`` drops a subtree), and writes the final tree into a page that
embeds the viewer's ``main.min.js`` shipped in the meshcat package. The page opens from
``file://`` with no network and no meshcat process.

Each command is decoded and applied inside its own ``try``/``catch`` in the page, so a mesh the
viewer cannot parse (ANYmal B's base .dae throws in three.js) does not stop the scene. When all
commands are applied the page sets ``window.crawlstanceReady = true`` and
``window.crawlstanceErrors`` (a list of failed command paths); ``window.crawlstanceSeek(t)``
pauses the animation and shows time ``t`` (seconds).
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node

VIEWER_JS = Path(str(meshcat.__file__)).parent / "viewer" / "dist" / "main.min.js"

_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; overflow: hidden; font-family: sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#crawlstance-caption {{ position: absolute; left: 8px; bottom: 8px; color: #fff;
  background: rgba(0, 0, 0, 0.45); padding: 4px 8px; border-radius: 4px; font-size: 13px;
  pointer-events: none; white-space: pre; }}
#crawlstance-player {{ position: absolute; right: 8px; bottom: 8px; display: none;
  align-items: center; gap: 8px; color: #fff; background: rgba(0, 0, 0, 0.45);
  padding: 4px 8px; border-radius: 4px; font-size: 13px; }}
#crawlstance-player button {{ width: 56px; }}
#crawlstance-time {{ width: 260px; }}
{css}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="crawlstance-caption">{caption}</div>
<div id="crawlstance-player">
<button id="crawlstance-play" type="button" title="play / pause">pause</button>
<input id="crawlstance-time" type="range" min="0" max="1" step="0.001" value="0">
<span id="crawlstance-clock">0.00 s</span>
</div>
<script>
{viewer_js}
</script>
<script id="crawlstance-commands" type="application/json">{commands}</script>
<script>
(function () {{
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  var errors = [];
  var commands = JSON.parse(document.getElementById("crawlstance-commands").textContent);
  for (var i = 0; i < commands.length; i++) {{
    try {{
      var raw = atob(commands[i][1]);
      var bytes = new Uint8Array(raw.length);
      for (var j = 0; j < raw.length; j++) bytes[j] = raw.charCodeAt(j);
      viewer.handle_command_bytearray(bytes);
    }} catch (err) {{
      errors.push(commands[i][0] + ": " + err);
      if (window.console) console.warn("crawlstance: command failed", commands[i][0], err);
    }}
  }}
  window.crawlstanceErrors = errors;
  window.crawlstanceDuration = viewer.animator.duration;
  window.crawlstanceSeek = function (t) {{
    viewer.animator.pause();
    viewer.animator.seek(t);
    viewer.animator.display_progress(t);
    viewer.render();
  }};
  var duration = viewer.animator.duration;
  if (duration > 0) {{
    // A play control in plain sight (meshcat's own is under Open Controls > Animations).
    var bar = document.getElementById("crawlstance-player");
    var button = document.getElementById("crawlstance-play");
    var slider = document.getElementById("crawlstance-time");
    var clock = document.getElementById("crawlstance-clock");
    bar.style.display = "flex";
    slider.max = duration;
    slider.step = duration / 1000;
    button.onclick = function () {{
      if (viewer.animator.playing) viewer.animator.pause(); else viewer.animator.play();
    }};
    slider.oninput = function () {{ window.crawlstanceSeek(parseFloat(slider.value)); }};
    var tick = function () {{
      var t = Math.min(viewer.animator.time, duration);
      if (viewer.animator.playing) slider.value = t;
      button.textContent = viewer.animator.playing ? "pause" : "play";
      clock.textContent = t.toFixed(2) + " / " + duration.toFixed(2) + " s";
      requestAnimationFrame(tick);
    }};
    tick();
  }}
  requestAnimationFrame(function () {{
    requestAnimationFrame(function () {{ window.crawlstanceReady = true; }});
  }});
}})();
</script>
{extra}
</body>
</html>
"""


#: Commands written with float32 numbers (labels start with these).
SINGLE = ("set_animation", "set_object")


def single_precision(packed: bytes) -> bytes:
    """A msgpack command with every float as float32 (7 significant digits: 0.1 um at 1 m,
    1e-7 of a unit quaternion; the picture needs far less), half the bytes of float64. Used
    for the animation (most of its bytes are floats) and the objects (their JSON's matrices and
    material numbers; meshes are float32 already); transforms and properties keep float64."""
    return umsgpack.packb(umsgpack.unpackb(packed), force_float_precision="single")


class HtmlRecorder:
    """A meshcat ``window`` that records commands into an in-process scene tree."""

    web_url: str | None = None

    def __init__(self) -> None:
        self.tree = SceneTree()

    def send(self, command: Any) -> None:
        """Apply one lowered meshcat command to the scene tree (same rules as meshcat's server)."""
        data = command.lower()
        kind = data["type"]
        path = [p for p in data.get("path", "").split("/") if p]
        packed = umsgpack.packb(data)
        if kind == "set_transform":
            find_node(self.tree, path).transform = packed
        elif kind == "set_object":
            node = find_node(self.tree, path)
            node.object = packed
            node.properties = []
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(packed)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = packed
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            raise ValueError(f"HtmlRecorder: unsupported meshcat command {kind!r}")

    def commands(self) -> list[tuple[str, bytes]]:
        """The scene as (label, msgpack bytes) in replay order (meshcat's ``walk`` order, the
        order a browser connecting to meshcat's server receives); animations last, so that
        every object they target exists when they load."""
        out: list[tuple[str, bytes]] = []
        animations: list[tuple[str, bytes]] = []

        def visit(node: Any, path: str) -> None:
            if node.object is not None:
                out.append((f"set_object {path}", node.object))
            for prop in node.properties:
                out.append((f"set_property {path}", prop))
            if node.transform is not None:
                out.append((f"set_transform {path}", node.transform))
            if node.animation is not None:
                animations.append(("set_animation", node.animation))
            for name, child in node.items():
                visit(child, f"{path}/{name}")

        visit(self.tree, "")
        return out + animations

    def html(
        self, title: str = "crawlstance", caption: str = "", chart: dict[str, Any] | None = None
    ) -> str:
        """The self-contained page (viewer JavaScript and all commands inline), with the
        timeline ``chart`` (``planner.replay.chart``) when given."""
        from planner.replay.chart import CHART_CSS, chart_html

        cmds = []
        for label, b in self.commands():
            packed = single_precision(b) if label.startswith(SINGLE) else b
            cmds.append([label, base64.b64encode(packed).decode("ascii")])
        # JSON inside a <script> tag: escape "</" so no string can close the tag.
        payload = json.dumps(cmds, separators=(",", ":")).replace("</", "<\\/")
        viewer_js = VIEWER_JS.read_text(encoding="utf-8").replace("</script", "<\\/script")
        return _PAGE.format(
            title=html.escape(title),
            caption=html.escape(caption),
            viewer_js=viewer_js,
            commands=payload,
            css=CHART_CSS if chart else "",
            extra=chart_html(chart) if chart else "",
        )

    def get_scene(self) -> str:
        """What ``meshcat.Visualizer.static_html()`` asks a window for."""
        return self.html()

    def write(
        self,
        path: str | Path,
        title: str = "crawlstance",
        caption: str = "",
        chart: dict[str, Any] | None = None,
    ) -> Path:
        """Write the page to ``path`` (parent folders created) and return the path."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(self.html(title, caption, chart), encoding="utf-8")
        return p

    def open(self) -> HtmlRecorder:
        return self

    def close(self) -> None:
        pass
