"""One self-contained HTML page per run, from its trace: the plan, the attempt tree, pictures, film, timings.

:func:`html_report` reads only the trace JSON (:mod:`grounding.trace`,
validated against its schema first) and, optionally, picture and animation
files, which are embedded as ``data:`` URIs. The page has inline CSS and a few
lines of inline JavaScript (expand or collapse every reason, show only the
failures); it loads nothing from the network.

The attempt tree is the paper's Fig. 5 as nested lists: every attempt under the
attempt of the previous step it continued from (its ``parent``); each node is
an element ``li.attempt`` with ``data-id``, ``data-outcome`` and, for the
executed ones, ``data-executed``; a failure's reason is shown in full on
hover (``title``) and on click (a ``<details>`` element holding the sentence
and every field of the structured reason).

Why hand-written HTML: the page is small and fixed, Python's :mod:`html`
escapes every value, and a template engine would be a dependency for a
single page.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any, Mapping, Sequence

from kb.errors import GroundingError

from .trace import plan_label, validate

__all__ = ["html_report", "write_report"]

_MIME = {".png": "image/png", ".gif": "image/gif", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
         ".svg": "image/svg+xml", ".mp4": "video/mp4", ".webm": "video/webm"}

_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:1.5em auto;max-width:1100px;color:#222;
line-height:1.35;padding:0 1em}
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.15em;border-bottom:1px solid #ccc;padding-bottom:.2em;
margin-top:1.6em}
.ok{color:#2f7d32}.failed{color:#b3261e}.meta{color:#555}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.2em .6em;text-align:left}
th{background:#f2f2f2}td.num{text-align:right;font-variant-numeric:tabular-nums}
ul.tree,ul.tree ul{list-style:none;margin:0;padding-left:1.4em;border-left:1px dashed #bbb}
ul.tree{border-left:none;padding-left:0}
li.attempt{margin:.25em 0}
li.attempt>details>summary,li.attempt>span.node{cursor:pointer;display:inline-block;padding:.1em .45em;
border-radius:4px;border:1px solid}
li.attempt[data-outcome=ok]>details>summary,li.attempt[data-outcome=ok]>span.node{background:#e3f4df;
border-color:#2f7d32}
li.attempt[data-outcome=failed]>details>summary{background:#fbe2de;border-color:#b3261e}
li.attempt[data-executed]>details>summary,li.attempt[data-executed]>span.node{font-weight:bold;
box-shadow:0 0 0 2px #2f7d32}
.why{margin:.3em 0 .3em 1em;padding:.4em .6em;background:#fafafa;border:1px solid #ddd;border-radius:4px;
font-size:.92em}
.why code{white-space:pre-wrap}
body.only-failures li.attempt[data-outcome=ok]:not(:has(li.attempt[data-outcome=failed]))>*{opacity:.35}
.media img,.media video{max-width:100%;border:1px solid #ccc;margin:.3em 0}
figure{margin:.5em 0}figcaption{color:#555;font-size:.9em}
button{margin-right:.5em}
"""

_JS = """
(function(){
  var body=document.body;
  function all(open){document.querySelectorAll('li.attempt details').forEach(function(d){d.open=open;});}
  document.getElementById('expand').addEventListener('click',function(){all(true);});
  document.getElementById('collapse').addEventListener('click',function(){all(false);});
  document.getElementById('failures').addEventListener('click',function(){body.classList.toggle('only-failures');});
  var n=document.querySelectorAll('li.attempt').length;
  var f=document.querySelectorAll('li.attempt[data-outcome=failed]').length;
  document.getElementById('count').textContent=n+' attempts, '+f+' failed';
})();
"""


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _data_uri(path: Path) -> tuple[str, str]:
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise GroundingError(f"cannot embed {path}: unknown type (use one of {', '.join(sorted(_MIME))})")
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise GroundingError(f"cannot read {path}: {e.strerror or e}") from None
    return mime, f"data:{mime};base64,{base64.b64encode(raw).decode('ascii')}"


def _reason_html(reason: Mapping[str, Any]) -> str:
    rows = "".join(f"<tr><th>{_e(k)}</th><td><code>{_e(json.dumps(v) if not isinstance(v, str) else v)}</code></td></tr>"
                   for k, v in reason.items() if k != "text")
    return f'<div class="why"><p>{_e(reason.get("text", ""))}</p><table class="fields">{rows}</table></div>'


def _executed(trace: Mapping[str, Any]) -> set[str]:
    return {str(x["attempt"]) for x in trace.get("learned", ()) if "attempt" in x} if trace.get("success") else set()


def _tree(plan: Mapping[str, Any], executed: set[str]) -> str:
    attempts = plan["attempts"]
    steps = plan["steps"]
    children: dict[str | None, list[Mapping[str, Any]]] = {}
    for a in attempts:
        children.setdefault(a["parent"], []).append(a)

    def node(a: Mapping[str, Any]) -> str:
        step = steps[a["step"]] if a["step"] < len(steps) else f"step {a['step'] + 1}"
        head = f"{_e(a['id'])} [{_e(a['alternative'])}]"
        mark = " data-executed" if a["id"] in executed else ""
        attrs = (f'class="attempt" data-id="{_e(a["id"])}" data-step="{a["step"]}" '
                 f'data-outcome="{_e(a["outcome"])}"{mark}')
        kids = children.get(a["id"], [])
        sub = f"<ul>{''.join(node(k) for k in kids)}</ul>" if kids else ""
        if a["outcome"] == "ok":
            return (f'<li {attrs}><span class="node" title="{_e(step)}: ok">{head} ok</span>{sub}</li>')
        reason = a.get("reason") or {"kind": "unknown", "text": ""}
        op = a.get("op") or ""
        op_name = op.split("(")[0]
        title = f"{step}: {op_name}: {reason.get('text', '')}"
        return (f'<li {attrs}><details><summary title="{_e(title)}">{head} <span class="failed">failed: '
                f'{_e(reason.get("kind", ""))}</span></summary>{_reason_html({**reason, "operation": op})}</details>'
                f"{sub}</li>")

    return f'<ul class="tree">{"".join(node(a) for a in children.get(None, []))}</ul>'


def _plan(plan: Mapping[str, Any], executed: set[str]) -> str:
    head = plan_label(plan["replan"])
    steps = "".join(f"<li><code>{_e(s)}</code></li>" for s in plan["steps"])
    out = [f'<section class="plan" data-replan="{plan["replan"]}"><h3>{_e(head)}: '
           f'<span class="{"ok" if plan["result"] == "success" else "failed"}">{_e(plan["result"])}</span> '
           f'<span class="meta">({len(plan["attempts"])} attempts, {plan.get("backtracks", 0)} backtracks)</span>'
           f"</h3><ol>{steps}</ol>"]
    f = plan.get("failure")
    if f:
        out.append(f'<p class="failed">&rarr; <code>{_e(f.get("fact", ""))}</code> written: {_e(f.get("reason", ""))}</p>')
    out.append(_tree(plan, executed))
    out.append("</section>")
    return "".join(out)


def _times(trace: Mapping[str, Any]) -> str:
    t, c = trace["times"], trace["counts"]
    rows = [("planning", t["planning"], ""), ("IK", t["ik"], c["ik"]), ("collision checks", t["collision"],
            c["collision"]), ("motion planning", t["motion"], c["motion"]), ("execution", t["execution"], ""),
            ("total", t["total"], "")]
    body = "".join(f'<tr><td>{_e(n)}</td><td class="num">{s:.3f}</td><td class="num">{_e(k)}</td></tr>'
                   for n, s, k in rows)
    out = f'<table id="times"><tr><th>time</th><th>seconds</th><th>calls</th></tr>{body}</table>'
    dev = trace.get("execution", {}).get("deviations") or {}
    if dev:
        rows_d = "".join(f'<tr><td>{_e(n)}</td><td class="num">{d["distance"] * 1000:.1f}</td>'
                         f'<td class="num">{d["angle_deg"]:.1f}</td></tr>' for n, d in sorted(dev.items()))
        out += ("<table id=\"deviations\"><tr><th>object</th><th>executed vs simulated (mm)</th><th>(deg)</th></tr>"
                f"{rows_d}</table>")
    return out


def _tracking(motion: Mapping[str, Any]) -> str:
    """A table of every executed path: its step, operation, commanded duration and tracking error (``""`` if none
    was measured)."""
    rows = []
    for k, seg in enumerate(motion.get("segments", ())):
        m = seg.get("measured")
        if seg.get("kind") != "path" or not m:
            continue
        traj = seg.get("trajectory") or {}
        dur = (traj.get("row_times") or [0.0])[-1]
        rows.append(f'<tr><td class="num">{k}</td><td>{_e(seg["step"] + 1)} {_e(seg.get("step_name", ""))}: '
                    f'{_e(seg.get("op") or "move")} ({_e(seg["attempt"])})</td><td>{_e(", ".join(seg["arms"]))}</td>'
                    f'<td class="num">{dur:.2f}</td><td class="num">{len(m["times"])}</td>'
                    f'<td class="num">{m["max_error"]:.4f}</td><td class="num">{m["mean_error"]:.4f}</td></tr>')
    if not rows:
        return ""
    return ('<table id="tracking"><tr><th>segment</th><th>step</th><th>arms</th><th>commanded (s)</th>'
            "<th>samples</th><th>max joint error (rad)</th><th>mean (rad)</th></tr>" + "".join(rows) + "</table>")


def _media(images: Sequence[Path], animation: Path | None) -> str:
    parts = []
    if animation is not None:
        mime, uri = _data_uri(animation)
        if mime.startswith("video/"):
            parts.append(f'<figure id="animation"><video controls loop muted src="{uri}"></video>'
                         f"<figcaption>{_e(animation.name)}</figcaption></figure>")
        else:
            parts.append(f'<figure id="animation"><img alt="the executed motion" src="{uri}">'
                         f"<figcaption>{_e(animation.name)}</figcaption></figure>")
    for p in images:
        _, uri = _data_uri(p)
        parts.append(f'<figure class="picture"><img alt="{_e(p.name)}" src="{uri}"><figcaption>{_e(p.name)}'
                     "</figcaption></figure>")
    return "".join(parts)


def html_report(trace: Mapping[str, Any], *, images: Sequence[str | Path] = (), animation: str | Path | None = None,
                source: str = "trace", notes: Sequence[str] = ()) -> str:
    """The page for one run (see the module docstring).

    :param trace: the trace document; it must validate against the trace schema.
    :param images: picture files to embed (PNG, GIF, JPEG, SVG).
    :param animation: the run's film (GIF or MP4), embedded first.
    :param source: the trace's file name, for errors.
    :param notes: sentences shown with the pictures (e.g. why some could not be drawn), each in a
        ``p.picture-note``.
    :raises GroundingError: for a trace that does not validate or a file that cannot be read.
    """
    validate(trace, source=source)
    executed = _executed(trace)
    title = f"{trace['scene'] or 'run'}: {trace['goal']}"
    status = "success" if trace["success"] else "failed"
    motion = trace.get("motion") or {}
    media = _media([Path(p) for p in images], Path(animation) if animation is not None else None)
    facts = " ".join(f"<code>{_e(f)}</code>" for f in trace["final_facts"])
    body = [
        f"<h1>{_e(title)}</h1>",
        f'<p class="meta">robot <b>{_e(trace["robot"])}</b>, seed {_e(trace["seed"])}, planner {_e(trace["planner"])}'
        f", {len(trace['plans'])} plan(s), {trace['backtracks']} backtrack(s), {trace['replans']} replan(s), "
        f'{len(motion.get("segments", ()))} motion segment(s)</p>',
        # a successful run's message begins with "success:" itself; a failed one says why, after "failed:"
        f'<p id="outcome" class="{status}">' + ("" if trace["success"] else "<b>failed</b>: ") +
        f'{_e(trace["message"])}</p>',
        "<h2>Plan</h2>",
        "<ol id=\"plan\">" + "".join(f"<li><code>{_e(s)}</code></li>" for s in
                                    (trace["plans"][-1]["steps"] if trace["plans"] else [])) + "</ol>",
        "<h2>Attempts</h2>",
        '<p><button id="expand">expand all reasons</button><button id="collapse">collapse all</button>'
        '<button id="failures">highlight failures</button> <span id="count" class="meta"></span></p>',
        '<div id="attempts">' + "".join(_plan(p, executed) for p in trace["plans"]) + "</div>",
    ]
    if media or notes:
        said = "".join(f'<p class="picture-note meta">{_e(n)}</p>' for n in notes)
        body += ["<h2>Pictures</h2>", f'{said}<div class="media">{media}</div>']
    body += ["<h2>Timings</h2>", _times(trace)]
    tracking = _tracking(motion)
    if tracking:
        body += ["<h2>Tracking</h2>", "<p class=\"meta\">Per executed path, the joints measured in the physics "
                 "against the commanded trajectory at the same simulated times.</p>", tracking]
    body += ["<h2>Final facts</h2>", f"<p>{facts or '(none)'}</p>"]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{_e(title)}</title>"
            f"<style>{_CSS}</style></head><body>{''.join(body)}<script>{_JS}</script></body></html>\n")


def write_report(trace_path: str | Path, out: str | Path, *, images: Sequence[str | Path] = (),
                 animation: str | Path | None = None, notes: Sequence[str] = ()) -> Path:
    """Read a trace file and write its page to ``out`` (see :func:`html_report`).

    :raises GroundingError: for a file that is not JSON or not a valid trace (naming the file).
    """
    from .trace import read_trace

    src = Path(trace_path)
    data = read_trace(src, check=False)
    page = html_report(data, images=images, animation=animation, source=str(src), notes=notes)
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(page, encoding="utf-8")
    return target
