"""The typed form of values (docs/typed-knowledge.md) and the new form of each old text form.

One table says which ``pc:`` term takes which typed value: a node with typed
components (:data:`TERMS`: ``pc:size [ a pc:Extent ; pc:x 0.14 ; ... ]``) or
an IRI (:data:`REFERENCES`: ``pc:hand p:two_finger``). The same table serves
the readers, which refuse the old text form with the new form computed from
the old value (:func:`new_turtle`, :func:`new_yaml`), and ``pragmata migrate``
(:mod:`kb.migrate`), which writes that new form into the file.

Numbers keep the digits they were written with (``0.20`` stays ``0.20``); a
whole number gets ``.0`` so that every Turtle quantity is an ``xsd:decimal``;
exponent notation is spelled out as a decimal. NaN and infinities, which no
decimal can hold, become ``xsd:double`` literals (the readers refuse them, as
they refused the text). Positions and vectors always state x, y and z (a
SPARQL query can then read them without ``OPTIONAL``); angles are stated when
they are not 0.
"""

from __future__ import annotations

import contextlib
import re
from contextvars import ContextVar
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from typing import Iterator, Sequence

from .errors import WorldError
from .namespaces import OBJ, XSD

__all__ = ["BODY", "CannotConvert", "OldForm", "REFERENCES", "SCENE_KEYS", "TERMS", "TypedValue", "convert",
           "new_reference", "new_turtle", "new_yaml", "scene_value", "yaml_text"]

#: namespace of template bodies: ``pc:body <https://w3id.org/pragmata/body#object.pick>`` names the
#: registered body ``object.pick`` (the registry still resolves only the names installed code registers)
BODY = "https://w3id.org/pragmata/body#"

#: ``pc:`` terms whose value is a typed node, and the node type
TERMS: dict[str, str] = {
    **{t: "Pose" for t in ("offset", "pose", "origin", "graspFrame", "approachFrame", "tcp", "basePose",
                           "mountPose")},
    "size": "Extent", "axis": "Vector", "home": "JointValue", "fixedJoint": "JointValue",
    "gripperJoint": "GripperJoint", "baseBounds": "Bounds", "baseSpeed": "Speed",
}
#: ``pc:`` terms whose value names something by IRI, and the namespace of the names
REFERENCES: dict[str, str] = {"hand": OBJ, "measuredOn": OBJ, "body": BODY}

#: components of each node type, in order; ``True``: stated even when 0
COMPONENTS: dict[str, tuple[tuple[str, bool], ...]] = {
    "Pose": (("x", True), ("y", True), ("z", True), ("roll", False), ("pitch", False), ("yaw", False)),
    "Extent": (("x", True), ("y", True), ("z", True)),
    "Vector": (("x", True), ("y", True), ("z", True)),
    "Bounds": (("xmin", True), ("ymin", True), ("xmax", True), ("ymax", True)),
    "Speed": (("linear", True), ("angular", True)),
}

#: scene keys with a pose (YAML mapping keys, in order, and whether each is stated when 0)
SCENE_KEYS: dict[str, tuple[tuple[str, bool], ...]] = {
    "pose": COMPONENTS["Pose"], "robot_pose": COMPONENTS["Pose"], "table": COMPONENTS["Pose"],
    "robot": COMPONENTS["Pose"],  # a layout's start of a robot
    "at": (("x", True), ("y", True), ("yaw", False)),
}

#: whether the readers read the old text form instead of refusing it: only while ``pragmata migrate`` reads a
#: file as it was, to compare it with the file migrated (:func:`reading_old_forms`)
_READ_OLD: ContextVar[bool] = ContextVar("read_old_forms", default=False)


@contextlib.contextmanager
def reading_old_forms() -> Iterator[None]:
    """Within this block the readers read old text forms as they always did, instead of refusing them."""
    token = _READ_OLD.set(True)
    try:
        yield
    finally:
        _READ_OLD.reset(token)


def old_forms_read() -> bool:
    """Whether old text forms are read (inside :func:`reading_old_forms`) rather than refused."""
    return _READ_OLD.get()


_PLAIN = re.compile(r"[+-]?(0|[1-9][0-9]*)(\.[0-9]+)?")
_DOUBLE = f"<{XSD}double>"


class CannotConvert(ValueError):
    """An old value whose new form cannot be computed (not numbers, the wrong count); says why."""


@dataclass(frozen=True)
class TypedValue:
    """A typed value computed from an old text form: a node type and its components, or an IRI.

    :param kind: a node type (``Pose``, ``JointValue``, ...) or ``"IRI"``.
    :param parts: (component, number as written) pairs; a joint's name is ``("joint", name)``.
    :param iri: the IRI of a reference.
    """

    kind: str
    parts: tuple[tuple[str, str], ...] = ()
    iri: str = ""


@dataclass(frozen=True)
class OldForm:
    """An old text form found in a file, and its new form (the data of an ``old_form`` error).

    :param term: the ``pc:`` term or scene key (``size``, ``at``).
    :param old: the old value as written (``"0.14 0.055 0.20"``).
    :param new: the new form as it is written in that file's language, or ``""`` if it cannot be computed.
    :param reason: why it cannot be computed, when it cannot.
    """

    term: str
    old: str
    new: str
    reason: str = ""


def _tokens(text: str) -> list[str]:
    return text.replace(",", " ").split()


def _number(tok: str, what: str) -> Decimal:
    try:
        d = Decimal(tok)
    except InvalidOperation:
        raise CannotConvert(f"{what}: {tok!r} is not a number") from None
    return d


def _numbers(text: str, counts: Sequence[int], what: str) -> list[str]:
    toks = _tokens(text)
    if len(toks) not in counts:
        want = " or ".join(str(c) for c in counts)
        raise CannotConvert(f"{what} {text!r} has {len(toks)} numbers; expected {want}")
    for t in toks:
        _number(t, what)
    return toks


def _node(kind: str, toks: list[str], names: tuple[tuple[str, bool], ...] | None = None) -> TypedValue:
    names = names or COMPONENTS[kind]
    parts = tuple((n, t) for (n, always), t in zip(names, toks) if always or Decimal(t) != 0)
    return TypedValue(kind, parts)


def convert(term: str, text: str, joints: Sequence[str] | None = None) -> list[TypedValue]:
    """The typed value(s) of ``pc:term`` written as the text ``text`` (several for a home configuration).

    :param joints: the names of the chain's movable joints, root to tip (``pc:home`` only).
    :raises CannotConvert: if the text is not what the old form held.
    """
    kind = TERMS[term]
    what = f"pc:{term}"
    if kind == "Pose":
        toks = _numbers(text, (3, 6), what)
        return [_node("Pose", toks)]
    if kind == "Extent":
        return [_node("Extent", _numbers(text, (2, 3), what))]
    if kind == "Vector":
        return [_node("Vector", _numbers(text, (3,), what))]
    if kind == "Bounds":
        return [_node("Bounds", _numbers(text, (4,), what))]
    if kind == "Speed":
        return [_node("Speed", _numbers(text, (2,), what))]
    toks = _tokens(text)
    if term == "home":
        if joints is None:
            raise CannotConvert(f"{what} {text!r}: the names of the chain's joints are unknown (the robot's URDF "
                                "cannot be read), so the values cannot be keyed by joint")
        toks = _numbers(text, (len(joints),), f"{what} (the chain has {len(joints)} joints: {', '.join(joints)})")
        return [TypedValue("JointValue", (("joint", j), ("value", t))) for j, t in zip(joints, toks)]
    if term == "fixedJoint":
        if len(toks) != 2:
            raise CannotConvert(f"{what} {text!r} must be '<joint> <value>'")
        _number(toks[1], what)
        return [TypedValue("JointValue", (("joint", toks[0]), ("value", toks[1])))]
    if len(toks) not in (1, 3):  # gripperJoint
        raise CannotConvert(f"{what} {text!r} must be '<joint>' or '<joint> <open value> <closed value>'")
    for t in toks[1:]:
        _number(t, what)
    return [TypedValue("GripperJoint", (("joint", toks[0]), *zip(("open", "closed"), toks[1:])))]


def new_reference(term: str, text: str) -> TypedValue:
    """The IRI a name in text stands for (``"two_finger"`` -> ``p:two_finger``).

    :raises CannotConvert: for text that is no name.
    """
    name = text.strip()
    if not name or any(c.isspace() or c in '<>"{}|^`\\' for c in name):
        raise CannotConvert(f"pc:{term} {text!r} is not a name")
    return TypedValue("IRI", iri=REFERENCES[term] + name)


# --- writing ----------------------------------------------------------------------
def turtle_number(tok: str) -> str:
    """A number as a Turtle literal: an ``xsd:decimal`` as written where it can be."""
    d = Decimal(tok)
    if d.is_nan():
        return f'"NaN"^^{_DOUBLE}'
    if d.is_infinite():
        return f'"{"-" if d < 0 else ""}INF"^^{_DOUBLE}'
    if _PLAIN.fullmatch(tok):
        t = tok.lstrip("+")
        return t if "." in t else t + ".0"
    if abs(d.adjusted()) > 30:  # 1e308: kept a double (a decimal of 300 digits helps nobody)
        return tok.lstrip("+")
    t = format(d, "f")
    return t if "." in t else t + ".0"


def yaml_number(tok: str) -> str:
    """A number as a YAML 1.1 number (PyYAML reads ``1e-3`` as text, so exponents are spelled out)."""
    d = Decimal(tok)
    if d.is_nan():
        return ".nan"
    if d.is_infinite():
        return "-.inf" if d < 0 else ".inf"
    if _PLAIN.fullmatch(tok):
        return tok.lstrip("+")
    if abs(d.adjusted()) > 30:
        m, _, e = f"{d:e}".partition("e")
        return f"{m if '.' in m else m + '.0'}e{e if e[0] in '+-' else '+' + e}"
    return format(d, "f")


def _literal(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def turtle_text(value: TypedValue, prefixes: dict[str, str] | None = None) -> str:
    """One typed value in Turtle (``prefixes``: the file's own, for ``p:two_finger`` rather than a full IRI)."""
    if value.kind == "IRI":
        for prefix, ns in sorted((prefixes or {}).items()):
            local = value.iri[len(ns):]
            if value.iri.startswith(ns) and re.fullmatch(r"[A-Za-z_][\w.-]*(?<!\.)", local):
                return f"{prefix}:{local}"
        return f"<{value.iri}>"
    parts = [f"a pc:{value.kind}"]
    for name, v in value.parts:
        parts.append(f"pc:{name} {_literal(v) if name == 'joint' else turtle_number(v)}")
    return "[ " + " ; ".join(parts) + " ]"


def new_turtle(term: str, text: str, *, joints: Sequence[str] | None = None,
               prefixes: dict[str, str] | None = None, sep: str = " , ") -> str:
    """The new form of ``pc:term "text"`` as Turtle (the value only).

    :raises CannotConvert: if it cannot be computed.
    """
    if term in REFERENCES:
        return turtle_text(new_reference(term, text), prefixes)
    return sep.join(turtle_text(v, prefixes) for v in convert(term, text, joints))


def scene_value(key: str, text: str) -> dict[str, str]:
    """The components of a scene's ``key: "x y ..."`` (``at``, ``pose``, ``robot_pose``, a layout's table).

    :raises CannotConvert: for text that is not 3 or 6 numbers (a pose) or 2 or 3 (``at``).
    """
    names = SCENE_KEYS[key]
    toks = _numbers(text, (2, 3) if key == "at" else (3, 6), key)
    return {n: t for (n, always), t in zip(names, toks) if always or Decimal(t) != 0}


def yaml_text(parts: dict[str, str]) -> str:
    """A flow mapping of numbers: ``{x: 0.6, y: -0.15, yaw: 90}``."""
    return "{" + ", ".join(f"{k}: {yaml_number(v)}" for k, v in parts.items()) + "}"


def new_yaml(key: str, text: str) -> str:
    """The new form of a scene's ``key: "text"``.

    :raises CannotConvert: if it cannot be computed.
    """
    return yaml_text(scene_value(key, text))


def old_form(term: str, text: str, *, joints: Sequence[str] | None = None, yaml: bool = False) -> OldForm:
    """The :class:`OldForm` of an old value, its new form computed where it can be."""
    try:
        new = new_yaml(term, text) if yaml else new_turtle(term, text, joints=joints, prefixes={"p": OBJ})
        return OldForm(term, text, new)
    except CannotConvert as e:
        return OldForm(term, text, "", str(e))


def refusal(found: OldForm, yaml: bool = False) -> str:
    """The message of an ``old_form`` error: what was found, the new form, and ``pragmata migrate``."""
    if yaml:
        old = f"{found.term}: {_literal(found.old)}"
        use = f"use {found.term}: {found.new}" if found.new else \
            f"write it as a mapping of numbers ({_example(found.term)}; {found.reason})"
    else:
        old = f"pc:{found.term} {_literal(found.old)}"
        use = f"use pc:{found.term} {found.new}" if found.new else \
            f"write it as {_example(found.term)} ({found.reason})"
    return f"{old} is the old text form: {use}; `pragmata migrate FILE` rewrites old forms in place"


def _example(term: str) -> str:
    if term in SCENE_KEYS:
        return "{" + ", ".join(f"{n}: ..." for n, _ in SCENE_KEYS[term]) + "}"
    if term in REFERENCES:
        return "an IRI" + (" (p:NAME)" if REFERENCES[term] == OBJ else f" (<{REFERENCES[term]}NAME>)")
    kind = TERMS[term]
    names = [n for n, _ in COMPONENTS.get(kind, ())] or (["joint", "value"] if kind == "JointValue"
                                                          else ["joint", "open", "closed"])
    return f"[ a pc:{kind} ; " + " ; ".join(f"pc:{n} ..." for n in names) + " ]" + \
        (" per joint" if term == "home" else "")


class OldWorldValue(ValueError):
    """A world statement in the old text form (``pc:position "0.5 0 0.75"``, ``pc:jointValues "pump_joint=0"``),
    refused with its new form; ``found`` is its :class:`OldForm`. A world graph is written by pragmata in the
    typed form only, so such a statement comes from a hand-written UPDATE or instance file."""

    def __init__(self, found: OldForm) -> None:
        use = f"use pc:{found.term} {found.new}" if found.new else f"write it as typed nodes ({found.reason})"
        super().__init__(f"pc:{found.term} {_literal(found.old)} is the old text form: {use}")
        self.found = found


def world_old_form(term: str, text: str) -> OldWorldValue:
    """The refusal of a world pose (``position``, ``robotBase``) or joint values (``jointValues``) in text."""
    if term == "jointValues":
        parts = [kv.partition("=") for kv in text.split()]
        if parts and all(k and sep and v for k, sep, v in parts):
            new = " , ".join(f'[ a pc:JointValue ; pc:joint "{k}" ; pc:value {v} ]' for k, _, v in parts)
            return OldWorldValue(OldForm(term, text, new))
        return OldWorldValue(OldForm(term, text, "", "one pc:JointValue node per joint"))
    found = old_form("pose", text)
    return OldWorldValue(OldForm(term, text, found.new, found.reason))


def old_world_error(what: str, e: OldWorldValue) -> WorldError:
    """A :class:`WorldError` for a world statement in the old text form, its new form as data (``kind``
    ``old_form``, ``term``, ``old``, ``new``)."""
    err = WorldError(f"{what}: {e}")
    err.kind, err.term, err.old, err.new = "old_form", e.found.term, e.found.old, e.found.new  # type: ignore[attr-defined]
    return err
