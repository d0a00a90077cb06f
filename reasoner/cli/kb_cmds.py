"""CLI commands of the knowledge base: ``query``, ``classes``, ``show``, ``check``.

Each is a thin layer over :mod:`kb`: it loads the knowledge base (packaged
ontology, ``PRAGMATA_ONTOLOGY_PATH``, ``--ontology DIR``), optionally a scene's
world, calls one library function and prints the answer.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from kb import KnowledgeBase, QueryResult
from kb.describe import Description, describe, pose_text
from kb.errors import QueryError, where
from kb.results import FORMATS as RESULT_FORMATS, write_results
from kb.store import is_update, term_text

from .common import (PATH, app, check_output_path, echo, fail, handle_errors, ontology_option, open_kb,
                     progress, scene_option, table_text)
from .shared_kb import shared_world, url as shared_url


def _cells(res: QueryResult) -> list[list[str]]:
    return [["" if t is None else str(term_text(t, res.prefixes)) for t in row] for row in res.rows]


def _select_table(res: QueryResult) -> str:
    n = len(res.rows)
    return table_text(res.variables, _cells(res)) + f"\n({n} row{'s' if n != 1 else ''})"


#: ``table`` (for people; CONSTRUCT as Turtle, ASK as true/false) and the W3C formats of :mod:`kb.results`
FORMATS: tuple[str, ...] = ("table", *RESULT_FORMATS)


def _write_bytes(data: bytes) -> None:
    """Write a result document exactly as serialized (CSV keeps its CRLF), with a final newline."""
    echo(data if data.endswith(b"\n") else data + b"\n", nl=False)


def _read_query(text: str | None, file: Path | None) -> str:
    if text is not None and file is not None:
        raise fail("give the query either as an argument or with -f FILE, not both", 2)
    if file is not None:
        try:
            return file.read_text(encoding="utf-8")
        except OSError as e:
            raise fail(f"{where(file)}: cannot read query file: {e.strerror}", 2) from None
    if text == "-" or (text is None and not sys.stdin.isatty()):
        data = sys.stdin.read()
        if data.strip():
            return data
    if text is None or not text.strip():
        raise fail("no query: give SPARQL text, -f FILE, or '-' to read standard input", 2)
    return text


@app.command("query")
@click.argument("text", required=False, help="SPARQL SELECT/ASK/CONSTRUCT or UPDATE text ('-' reads standard input).")
@click.option("--file", "-f", type=PATH, help="Read the query from this file.")
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="table",
              help="table (for people), or a standard: json, xml, csv, tsv (W3C SPARQL results; ASK: json, xml), "
                   "turtle, ntriples (CONSTRUCT).")
@click.option("--update", "-u", is_flag=True, help="Run as SPARQL UPDATE (detected from the first keyword otherwise).")
@click.option("--save", type=PATH, help="After an UPDATE, save the world here (atomically; .trig/.nq: every graph, "
              ".ttl: the world graph only).")
@scene_option
@ontology_option
def query_cmd(text: str | None, file: Path | None, fmt: str, update: bool, save: Path | None, scene: Path | None,
              ontology: tuple[Path, ...]) -> None:
    """Run SPARQL over ontology + world; prefixes pc: p: w: rdf: rdfs: owl: xsd: are bound.

    \b
    Example:
      pragmata query 'SELECT ?c WHERE { ?c rdfs:subClassOf* p:_container }'
    """
    sparql = _read_query(text, file)
    if (update or is_update(sparql)) and save is None and shared_url() is None:  # --kb: committed to the server
        raise fail("an UPDATE changes only this run's copy of the knowledge base, which is discarded when pragmata "
                   "exits: give --save FILE to keep the world it leaves", 2)
    if save is not None:
        check_output_path(save, "--save")
    with handle_errors():
        kb = open_kb(ontology, scene)
        if update or is_update(sparql):
            before = len(kb.store)
            shared = shared_world()
            if shared is not None:  # one transaction on the server (re-read and redone on a conflict)
                _, commit = shared.transact(lambda k: k.update(sparql))
                echo(f"update committed to {shared.client.url}: " + (
                    f"version {commit.version}, +{len(commit.added)} -{len(commit.removed)} statements"
                    if commit else "nothing changed"))
            else:
                kb.update(sparql)
                echo(f"update done: {before} -> {len(kb.store)} triples")
            if save is not None:
                echo(f"world saved to {where(kb.world.save(save))}")
            return
        if save is not None:
            raise QueryError("--save writes the world after an UPDATE; this is a query")
        if fmt != "table":
            _write_bytes(write_results(kb.store, sparql, fmt))
            return
        res = kb.query(sparql)
    if res.kind == "ask":
        echo("true" if res.boolean else "false")
    elif res.kind == "select":
        echo(_select_table(res))
    else:
        echo(res.turtle().rstrip("\n"))


def _tree_lines(kb: KnowledgeBase, instances: dict[str, list[str]] | None) -> list[str]:
    lines: list[str] = []
    shown: set[str] = set()

    def label(c: str) -> str:
        info = kb.classes[c]
        text = f"{c} * (abstract)" if info.abstract else c
        if instances and instances.get(c):
            text += f"  [{', '.join(instances[c])}]"
        return text

    def walk(root: str) -> None:  # depth first with an explicit stack: a 3000-level chain is fine
        todo: list[tuple[str, str, bool, bool]] = [(root, "", True, True)]
        while todo:
            c, prefix, last, top = todo.pop()
            branch = "" if top else ("└── " if last else "├── ")
            again = c in shown and kb.children(c)
            lines.append(prefix + branch + label(c) + ("  (see above)" if again else ""))
            if again:
                continue
            shown.add(c)
            kids = kb.children(c)
            inner = prefix + ("" if top else ("    " if last else "│   "))
            todo.extend((k, inner, i == len(kids) - 1, False) for i, k in reversed(list(enumerate(kids))))

    for root in kb.roots():
        walk(root)
    return lines


@app.command("classes")
@scene_option
@ontology_option
def classes_cmd(scene: Path | None, ontology: tuple[Path, ...]) -> None:
    """Print the functional object class tree from its roots; abstract classes are starred."""
    with handle_errors():
        kb = open_kb(ontology, scene)
        by_class: dict[str, list[str]] | None = None
        if scene is not None:
            by_class = {}
            for name in kb.world.instances():
                by_class.setdefault(kb.world.class_of(name), []).append(name)
        lines = _tree_lines(kb, by_class)
    n_abs = sum(1 for c in kb.classes.values() if c.abstract)
    echo("\n".join(lines))
    echo(f"\n{len(kb.classes)} classes, {n_abs} abstract (* = abstract functional object class)")


def _measured_hand_lines(d: Description) -> list[str]:
    """``hands (measured on the URDF):`` and per manipulator its opening range, closed gap, finger depth and
    tool frame (millimetres), or why it cannot be measured."""
    out = ["hands (measured on the URDF):"]
    for h in d.hands:
        if h.measure is None:
            out.append(f"  {h.arm or d.name}: cannot be measured: {h.error}")
            continue
        m = h.measure
        between = "between the finger pads" if m.tcp_between else "NOT between the finger pads"
        out.append(f"  {h.arm} ({h.hand}): opening {m.closed_gap * 1000:.1f} .. {m.opening * 1000:.1f} mm, "
                   f"closed gap {m.closed_gap * 1000:.1f} mm, finger depth {m.finger_depth * 1000:.1f} mm, "
                   f"pads {m.finger_width * 1000:.1f} mm wide")
        out.append(f"    tool frame: {pose_text(h.tcp)} in {h.tip}, {between}, fingertips "
                   f"{m.tcp_inset * 1000:.1f} mm beyond it; gripper joints {', '.join(m.joints)}")
        if h.shoulder is not None:
            out.append(f"    shoulder (from the URDF): {' '.join(f'{v:g}' for v in h.shoulder)}")
    return out


def _show_lines(d: Description) -> list[str]:
    out: list[str] = []
    if d.kind == "instance":
        out.append(f"{d.name}: instance of {d.cls}")
        st = d.instance
        assert st is not None
        out.append(f"  pose:        {pose_text(st.pose) if st.pose is not None else '(none)'}")
        out.append(f"  probability: {st.probability:g}")
        if st.joint_values:
            out.append("  joints:      " + ", ".join(f"{k}={v:g}" for k, v in st.joint_values))
        out.append("  facts:       " + (", ".join(f"({' '.join(f)})" for f in st.facts) or "(none)"))
    else:
        out.append(f"{d.name}: class{' (abstract)' if d.abstract else ''}, defined at {d.defined_at}")
    if d.comment:
        out.append(f"  {d.comment}")
    out.append("class chain: " + " -> ".join(d.chain))
    if d.several_parents:  # then the chain is the order values are looked up in, not one line of parents
        out.append("parents:     " + "; ".join(f"{c} -> {', '.join(ps)}" for c, ps in d.several_parents)
                   + " (a value or template is taken from the first class of the chain that has it)")
    if d.kind == "class" and d.subclasses:
        out.append("subclasses:  " + ", ".join(d.subclasses))
    out.append("properties:")
    if d.props:
        rows = []
        for p in d.props:
            for i, text in enumerate(p.texts):
                rows.append([p.name, text, str(p.source)] if i == 0 else ["", text, ""])
        out += ["  " + line for line in table_text(["property", "value", "from"], rows).splitlines()]
    else:
        out.append("  (none)")
    if d.hands:
        out += _measured_hand_lines(d)
    out.append("grasp sets:")
    for gs in d.grasp_sets:
        n = len(gs.grasps)
        out.append(f"  {gs.hand} ({n} grasp{'s' if n != 1 else ''}, from {gs.source}): {', '.join(gs.names)}")
    if not d.grasp_sets:
        out.append("  (none)")
    out.append("task frames:")
    for frame, src in d.task_frames:
        link = f" on {frame.link}" if frame.link != "base" else ""
        out.append(f"  {frame.name:<8} at {pose_text(frame.pose)}{link}   from {src}")
    if not d.task_frames:
        out.append("  (none)")
    out.append("templates:")
    for use in d.templates:
        t = use.template
        if use.status == "own":
            how = "own"
        elif use.status == "inherited":
            how = f"inherited from {t.owner}"
        else:
            how = f"overridden by {use.overridden_by}"
        if use.overrides:
            how += f", overrides {', '.join(use.overrides)}"
        out.append(f"  {t.name:<24} {how:<34} {where(t.file, t.line)}")
    if not d.templates:
        out.append("  (none)")
    return out


def _hand_lines(kb: KnowledgeBase, name: str, hand: str) -> list[str]:
    """The grasps class or instance ``name`` gets for hand type ``hand``: each with where it comes from and
    whether it fits the hand."""
    from kb.graspsets import explain

    cls = kb.class_of(name)
    spec = kb.hand_spec(hand)  # an unknown hand type: the error names the closest
    found = explain(kb, cls, hand)
    head = (f"grasps of {cls} for hand type {hand} (opening {spec.max_opening:g} m, finger depth "
            f"{spec.finger_depth:g} m, tool frame {spec.tcp_inset:g} m inside the tips; hand types tried: "
            f"{', '.join(kb.hand_types(hand))}):")
    if found is None:
        return [head, "  (none: no class of its chain has a grasp set for these hand types)"]
    out = [head, f"  grasp set from {found.source}"]
    if not found.items and not found.empty:
        out.append("  (none: the set has no grasps)")
    rows = []
    for c in found.items:
        g = c.grasp
        width = f"{g.width:.4f}" if g.width is not None else "-"
        rows.append([g.name + (f"[{','.join(sorted(g.tags))}]" if g.tags else ""), width,
                     "fits" if c.misfit is None else f"does not fit: {c.misfit.text()}", c.where()])
    if rows:
        out += ["  " + line for line in table_text(["grasp", "width", "fit", "from"], rows).splitlines()]
    for p in found.empty:
        out.append(f"  no grasp from {p.where()}: {p.misfit.text()}")
    n = sum(1 for c in found.items if c.misfit is None)
    out.append(f"{n} of {len(found.items)} grasp(s) fit hand type {hand}")
    return out


@app.command("show")
@click.argument("name", help="A class (small_bottle, _container) or, with --scene, an instance.")
@click.option("--hand", help="List the grasps NAME gets for this hand type (two_finger, panda_hand, ...): where "
              "each comes from and whether it fits the hand.")
@scene_option
@ontology_option
def show_cmd(name: str, hand: str | None, scene: Path | None, ontology: tuple[Path, ...]) -> None:
    """Show a class or instance with its effective properties and where each came from.

    Also: the class chain, grasp sets by hand, task frames, and the templates
    it has, inherits or overrides. With --hand: the grasps for that hand type,
    each written (file:line) or generated (the pattern, its class, file:line),
    and whether it fits the hand.
    """
    with handle_errors():
        kb = open_kb(ontology, scene)
        lines = _hand_lines(kb, name, hand) if hand else _show_lines(describe(kb, name))
    echo("\n".join(lines))


@app.command("check")
@scene_option
@ontology_option
def check_cmd(scene: Path | None, ontology: tuple[Path, ...]) -> None:
    """Validate the ontology files against the SHACL shapes, then run the OWL reasoner HermiT (through
    owlready2; needs Java) over ontology + world.

    Exits 1 when a statement does not fit the shapes (each at its file and line), the knowledge base is
    inconsistent or a class is unsatisfiable.
    """
    from ..templates import shape_issues

    with handle_errors():
        from kb.owl import check_owl  # owlready2: only for this command

        shaped = [i for i in shape_issues(list(ontology)) if i.severity == "error"]
        for issue in shaped:
            echo(str(issue))
        if shaped:
            echo(f"{len(shaped)} statement(s) do not fit the shapes (kb/shapes/pragmata.ttl)", err=True)
            raise click.exceptions.Exit(1)
        kb = open_kb(ontology, scene)
        say = progress()
        if say is not None:
            say(f"running HermiT over the root ontology and {len(kb.world.instances())} instance(s) ...")
        report = check_owl(kb)
    counts = f"{report.classes} classes, {report.individuals} instances, {report.seconds:.1f} s"
    if not report.consistent:
        echo(f"HermiT: INCONSISTENT ({counts})")
        if report.explanation:
            echo(f"  {report.explanation}")
        raise click.exceptions.Exit(1)
    echo(f"HermiT: consistent ({counts})")
    echo("unsatisfiable classes: " + (", ".join(report.unsatisfiable) or "none"))
    echo("inferred subclass relations: " + ("none" if not report.inferred_subclasses else ""))
    for sub, sup in report.inferred_subclasses:
        echo(f"  {sub} subClassOf {sup}")
    echo("inferred class memberships: " + ("none" if not report.inferred_types else ""))
    for inst, cls in report.inferred_types:
        echo(f"  {inst} a {cls}")
    if report.memberships:
        echo("class memberships (entailed):")
        rows = [[inst, ", ".join(classes)] for inst, classes in report.memberships]
        echo("\n".join("  " + line for line in table_text(["instance", "classes"], rows).splitlines()))
    if report.unsatisfiable:
        raise click.exceptions.Exit(1)
