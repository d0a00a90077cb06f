"""The one exceptions module of pragmata: every error the library raises on bad
input derives from :class:`PragmataError`.

Messages quote the offending value and say where it came from: ``file:line``
for ontology and scene files, the position for SPARQL and PDDL text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


class PragmataError(Exception):
    """Root of every error pragmata raises on bad input or a failed task."""


def where(path: str | Path | None, line: int | None = None) -> str:
    """Format a source location as ``path:line`` (or ``path``, or ``<unknown>``)."""
    if path is None:
        return "<unknown>"
    text = str(path)
    try:
        rel = Path(text).resolve().relative_to(Path.cwd().resolve())
        text = str(rel)
    except (ValueError, OSError):
        pass
    return f"{text}:{line}" if line else text


class LocatedError(PragmataError):
    """An error about a place in a file; ``str()`` starts with ``file:line:``."""

    def __init__(self, message: str, *, path: str | Path | None = None, line: int | None = None) -> None:
        self.path = None if path is None else str(path)
        self.line = line
        self.message = message
        super().__init__(f"{where(path, line)}: {message}" if path is not None else message)


class OntologyError(LocatedError):
    """A malformed or inconsistent ontology file (syntax, unknown class, bad value)."""


class RobotError(OntologyError):
    """A robot description that is malformed or does not fit its URDF/SRDF.

    ``kind`` says what (``unknown_link``, ``home_limits``, ``home_collision``, ...; see
    ``docs/robots.md``), ``robot`` names the robot class; ``path``/``line`` locate the statement.
    ``severity`` is ``"error"``, or ``"warning"`` for what lint reports without failing.
    """

    def __init__(self, message: str, *, kind: str, robot: str = "", path: str | Path | None = None,
                 line: int | None = None, severity: str = "error") -> None:
        super().__init__(message, path=path, line=line)
        self.kind = kind
        self.robot = robot
        self.severity = severity


class OldTextFormError(LocatedError):
    """A value in the old text form, refused with its new form: ``kind`` is ``old_form``; ``term`` the ``pc:``
    term or scene key, ``old`` the old value's text, ``new`` the new form (``""`` when it cannot be computed).
    ``pragmata migrate`` rewrites old forms in place."""

    def __init__(self, message: str, *, term: str, old: str, new: str, path: str | Path | None = None,
                 line: int | None = None) -> None:
        super().__init__(message, path=path, line=line)
        self.kind = "old_form"
        self.term = term
        self.old = old
        self.new = new


class OldFormError(OldTextFormError, OntologyError):
    """An ontology value in the old text form (``pc:size "0.14 0.055 0.20"``), refused with its new form
    (``[ a pc:Extent ; pc:x 0.14 ; ... ]``); fields as :class:`OldTextFormError`."""


class SceneError(LocatedError):
    """A malformed scene file or a scene that names what the ontology lacks."""


class OldSceneFormError(OldTextFormError, SceneError):
    """A scene value in the old text form (``at: "0.6 -0.2"``), refused with its new form (``{x: 0.6, y: -0.2}``);
    fields as :class:`OldTextFormError`."""


class PhysicalError(SceneError):
    """A world that cannot be (:mod:`kb.physical`): an ``on`` that is no contact, bodies inside each other,
    an object on itself.

    :param kind: one of :data:`kb.physical.KINDS`.
    :param objects: the objects concerned (the object and its support, or the two bodies' objects).
    :param distance: metres: the gap (positive: above, negative: below the surface), how far outside the
        area, or how deep the bodies overlap; 0 for ``self_support``.
    :param path: the scene file or saved world; ``line`` the line of the object or fact.
    """

    def __init__(self, message: str, *, kind: str, objects: tuple[str, ...], distance: float,
                 path: str | Path | None = None, line: int | None = None) -> None:
        super().__init__(message, path=path, line=line)
        self.kind = kind
        self.objects = objects
        self.distance = distance


class QueryError(PragmataError):
    """A SPARQL query or update that does not parse or fails to run."""


class WorldError(PragmataError):
    """A world-graph operation on something that does not exist or does not fit."""


class WorldFormatError(WorldError):
    """A saved world file in a format version this pragmata does not read.

    ``kind`` is ``old_format`` (older than :data:`needed`) or ``new_format`` (newer); ``found`` is the
    file's version (1 for a file without one: written before saved worlds had versions), ``needed``
    the version read, ``path`` the file.
    """

    def __init__(self, message: str, *, path: str | Path, found: int, needed: int) -> None:
        super().__init__(message)
        self.path = str(path)
        self.found = found
        self.needed = needed
        self.kind = "old_format" if found < needed else "new_format"


class TemplateError(LocatedError):
    """An action template whose header or body is wrong (parse, types, body name)."""


class RequirementError(TemplateError):
    """A class that lacks what a template it can take part in requires (a task frame, a support area, ...).

    ``kind`` says what (``missing_task_frame``, ...), ``subject`` names the class; ``path``/``line`` locate it.
    """

    def __init__(self, message: str, *, kind: str, subject: str, path: str | Path | None = None,
                 line: int | None = None) -> None:
        super().__init__(message, path=path, line=line)
        self.kind = kind
        self.subject = subject


class DomainError(PragmataError):
    """A PDDL domain or problem that cannot be built (unknown object, predicate, ...)."""


class PlanningError(PragmataError):
    """A planner that fails, is unknown, or finds no plan."""


class ReasonerError(PragmataError):
    """The OWL reasoner cannot run (no Java) or fails; an inconsistency is a result, not this."""


class GroundingError(PragmataError):
    """Grounding a plan in simulation failed in a way that is not a geometric alternative."""


class MissingExtraError(PragmataError):
    """A command needs an optional part of pragmata that is not installed (:mod:`kb.extras`).

    :param name: what is missing: a Python module, a ROS package (``package://NAME``) or a program
    :param extra: the pip extra that installs it (``pip install 'pragmata[EXTRA]'``)
    """

    kind = "missing_extra"

    def __init__(self, message: str, *, name: str, extra: str) -> None:
        self.name = name
        self.extra = extra
        super().__init__(message)



@dataclass(frozen=True)
class KbWarning:
    """Something a knowledge base accepted but a person should know (data, not an exception).

    ``kind`` says what it is: ``override`` (a later file replaces a value an
    earlier one stated for the same class), ``import`` (an ``owl:imports``
    that nothing pragmata loads answers). ``str()`` is ``file:line: message``
    like a located error; ``others`` are further places involved (the value
    that was overridden).
    """

    kind: str
    message: str
    path: str | None = None
    line: int | None = None
    others: tuple[tuple[str, int | None], ...] = field(default_factory=tuple)

    def __str__(self) -> str:
        return f"{where(self.path, self.line)}: {self.message}" if self.path is not None else self.message


class RemoteError(PragmataError):
    """A SPARQL server that cannot be reached, times out, refuses a write or answers wrongly.

    :param kind: ``unreachable``, ``timeout``, ``rejected`` (the server refused the
        request), ``protocol`` (an answer that does not parse), ``not_initialized``, ``mismatch``
        (the server's ontology differs from the local one), ``conflict`` or ``locked``.
    :param url: the endpoint that was asked.
    :param tx: the transaction id when a write's outcome is concerned (a time-out leaves it unknown).
    """

    def __init__(self, message: str, *, kind: str, url: str = "", tx: str | None = None) -> None:
        self.kind = kind
        self.url = url
        self.tx = tx
        super().__init__(message)


class ConflictError(RemoteError):
    """A write whose basis changed: another writer changed one of its objects since the world was read.

    :param conflicts: ``(object IRI, version read, version now)`` for each object that changed.
    :param expected: the world's version when it was read; ``found``: the server's version then.
    """

    def __init__(self, message: str, *, url: str = "", tx: str | None = None, expected: int = 0,
                 found: int | None = None, conflicts: tuple[tuple[str, int, int], ...] = ()) -> None:
        self.expected = expected
        self.found = found
        self.conflicts = conflicts
        super().__init__(message, kind="conflict", url=url, tx=tx)


class HandError(RobotError):
    """A robot's hand that its URDF and its Turtle statements do not let pragmata measure or drive.

    ``kind`` says what (``no_movable_gripper_joint``, ``unknown_gripper_joint``, ``gripper_joint_not_in_hand``,
    ``gripper_value_outside_limits``, ``finger_without_geometry``, ``fingers_one_side``, ``gap_not_monotonic``,
    ``gap_constant``); ``subject`` names the joint, link or manipulator; ``path``/``line`` locate the robot's
    Turtle statement. A robot's problem like any other (:class:`RobotError`: lint reports it).
    """

    def __init__(self, message: str, *, kind: str, subject: str, path: str | Path | None = None,
                 line: int | None = None, robot: str = "") -> None:
        super().__init__(message, kind=kind, robot=robot, path=path, line=line)
        self.subject = subject


class ClassDeclarationError(OntologyError):
    """A class declared in two files without saying so, or a class namespace that cannot be named.

    :param kind: ``collision`` (a second file declares a class another file declares, with no
        ``pc:refinement``), ``refinement`` (a ``pc:refinement`` with nothing to refine),
        ``prefix`` (a class namespace without a usable ``@prefix``, or one prefix for two namespaces),
        ``name`` (a local name that cannot be a class name)
    :param other: the other place involved (``file``, ``line``), e.g. the first declaration
    """

    def __init__(self, message: str, *, kind: str, path: str | Path | None = None, line: int | None = None,
                 other: tuple[str, int | None] | None = None) -> None:
        super().__init__(message, path=path, line=line)
        self.kind = kind
        self.other = other
