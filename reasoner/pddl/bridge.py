"""The bridge to the PyPI ``pddl`` parser: Lark parsing with positions, the
check for the subset pragmata supports, and conversion of ``pddl`` objects
into :mod:`reasoner.pddl.model`.

The ``pddl`` grammar is compiled into a Lark LALR parser with
``propagate_positions`` (``pddl``'s own parser attaches its transformer
inline, which loses positions); the tree is then transformed with ``pddl``'s
``DomainTransformer``/``ProblemTransformer``, whose errors arrive wrapped in a
``VisitError`` that names the tree node, hence a position. Every offset
reported here is in the caller's original text (names decoded, see
:mod:`reasoner.pddl.names`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from functools import cache
from typing import Any

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError
from pddl.core import Domain as PddlDomain
from pddl.core import Problem as PddlProblem
from pddl.logic.base import And as PddlAnd
from pddl.logic.base import Not as PddlNot
from pddl.logic.base import Or as PddlOr
from pddl.logic.predicates import Predicate as PddlAtom
from pddl.logic.terms import Variable as PddlVariable
from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY
from pddl.parser.domain import DomainTransformer
from pddl.parser.problem import ProblemTransformer

from kb.errors import DomainError

from .model import ROOT, SUPPORTED_REQUIREMENTS, Action, And, Atom, Domain, Not, Predicate, Problem, Type
from .names import TextMap, decode_in, decode_name, find_token, map_text


class Located(Exception):
    """An error with an offset in the caller's original text (internal to :mod:`reasoner.pddl`)."""

    def __init__(self, detail: str, offset: int | None) -> None:
        super().__init__(detail)
        self.detail = detail
        self.offset = offset


# --------------------------------------------------------------------------- lark

def _grammar_cache(start: str) -> str | bool:
    """Where Lark keeps the analysed grammar for ``start`` (pragmata's cache folder; ``False``: nowhere).

    Building the LALR tables costs each process about 0.3 s idle and 2-4 s on a loaded machine; Lark
    loads them back from this file when the grammar, the files it imports and the options are unchanged
    (it checks their hashes, and rebuilds on a file it cannot read)."""
    from kb.compose import cache_dir

    try:
        folder = cache_dir().parent / "grammars"
        folder.mkdir(exist_ok=True)
    except OSError:
        return False
    return str(folder / f"pddl-{start}.lark")


@cache
def _lark(start: str) -> Lark:
    return Lark(
        GRAMMAR_FILE.read_text(),
        parser="lalr",
        import_paths=[PARSERS_DIRECTORY],
        start=start,
        propagate_positions=True,
        cache=_grammar_cache(start),
    )


@cache
def _terminal_spelling() -> dict[str, str]:
    spelled = {"NAME": "a name", "NUMBER": "a number", "$END": "end of text", "QMARK": "?"}
    for term, literal in re.findall(r'^([A-Z_]+)\s*:\s*"([^"]*)"', GRAMMAR_FILE.read_text(), re.M):
        spelled[term] = literal
    return spelled


def _expected(names: Iterable[str]) -> str:
    spelled = _terminal_spelling()
    words = sorted({spelled.get(n, n.lower()) for n in names if not n.startswith("__")})
    return ", ".join(repr(w) for w in words)


def _syntax_detail(exc: UnexpectedInput, tmap: TextMap) -> tuple[str, int]:
    if isinstance(exc, UnexpectedEOF):
        return f"unexpected end of text (expected {_expected(exc.expected)})", len(tmap.original.rstrip())
    offset = tmap.original_offset(tmap.encoded_offset(exc.line, exc.column))
    if isinstance(exc, UnexpectedCharacters):
        return f"unexpected character {exc.char!r}", offset
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        if tok.type == "$END":
            return f"unexpected end of text (expected {_expected(exc.expected)})", len(tmap.original.rstrip())
        return f"unexpected {decode_in(str(tok.value))!r} (expected {_expected(exc.expected)})", offset
    return decode_in(str(exc).splitlines()[0]), offset


_UNSUPPORTED = {
    "OR": "'or'", "IMPLY": "'imply'", "EXISTS": "'exists'", "FORALL": "'forall'",
    "WHEN": "'when' (conditional effects)", "ONEOF": "'oneof'", "EQUAL_OP": "'=' (equality)",
    "GREATER_OP": "'>'", "GREATER_EQUAL_OP": "'>='", "LESSER_OP": "'<'", "LESSER_EQUAL_OP": "'<='",
    "ASSIGN": "'assign'", "INCREASE": "'increase'", "DECREASE": "'decrease'",
    "SCALE_UP": "'scale-up'", "SCALE_DOWN": "'scale-down'",
    "EITHER": "'either' types (Fast Downward rejects them)", "CONSTANTS": "':constants'",
    "FUNCTIONS": "':functions'", "DERIVED": "':derived'", "METRIC": "':metric'",
}
SUBSET = "pragmata supports conjunctions of atoms and negated atoms with :strips, :typing, :negative-preconditions"


def _subtrees(tree: Tree[Token]) -> list[Tree[Token]]:
    return list(tree.iter_subtrees())


def _check_subset(tree: Tree[Token], tmap: TextMap) -> None:
    """Reject what pragmata does not support, at the first place where it occurs."""

    def at(tok: Token) -> int:
        return tmap.original_offset(tmap.encoded_offset(tok.line or 1, tok.column or 1))

    found: list[tuple[int, str]] = []
    for sub in _subtrees(tree):
        tokens = [c for c in sub.children if isinstance(c, Token)]
        for tok in tokens:
            if tok.type in _UNSUPPORTED:
                found.append((at(tok), f"{_UNSUPPORTED[tok.type]} is not supported: {SUBSET}"))
        if sub.data == "requirements":
            for tok in tokens:
                if tok.value.startswith(":") and tok.type != "REQUIREMENTS" and tok.value not in SUPPORTED_REQUIREMENTS:
                    found.append((at(tok), f"requirement {tok.value} is not supported: {SUBSET}"))
        nots = [t for t in tokens if t.type == "NOT"]
        if sub.data == "gd" and nots:
            inner = sub.children[2]
            if not (isinstance(inner, Tree) and inner.data == "gd" and len(inner.children) == 1):
                found.append((at(nots[0]), f"only an atom can be negated: {SUBSET}"))
        if sub.data == "literal_name" and nots:
            found.append((at(nots[0]), "negative literals are not written in :init (what is not listed is false)"))
    if found:
        offset, detail = min(found)
        raise Located(detail, offset)


def _stable(detail: str) -> str:
    """Sort the items of ``{...}`` sets in a message, which Python prints in hash order."""

    def repl(match: re.Match[str]) -> str:
        items = sorted(i.strip() for i in match.group(1).split(","))
        return "{" + ", ".join(items) + "}"

    return re.sub(r"\{([^{}]*)\}", repl, detail)


def first_quoted_offset(message: str, text: str) -> int | None:
    for quoted in re.findall(r"'([^']+)'", message):
        offset = find_token(text, quoted)
        if offset is not None:
            return offset
    return None


def parse_tree(text: str, start: str) -> tuple[Any, TextMap]:
    """Parse to a ``pddl`` object; raise :class:`_Located` on any error."""
    tmap = map_text(text)
    try:
        tree = _lark(start).parse(tmap.encoded)
    except UnexpectedInput as exc:
        syntax, at = _syntax_detail(exc, tmap)
        raise Located(syntax, at) from exc
    _check_subset(tree, tmap)
    transformer = DomainTransformer() if start == "domain" else ProblemTransformer()
    try:
        return transformer.transform(tree), tmap
    except VisitError as exc:
        detail = _stable(decode_in(str(exc.orig_exc)))
        offset: int | None = first_quoted_offset(detail, text)
        if offset is None and isinstance(exc.obj, Tree) and not exc.obj.meta.empty:
            meta = exc.obj.meta
            offset = tmap.original_offset(tmap.encoded_offset(meta.line, meta.column))
        raise Located(detail, offset) from exc


# --------------------------------------------------------------------------- conversion

def _type_of(tags: Iterable[str]) -> str:
    tags = sorted(tags)
    if len(tags) > 1:
        raise DomainError(f"'either' types are not supported: {tags}")
    return decode_name(str(tags[0])) if tags else ROOT


def _term(term: Any) -> str:
    name = decode_name(str(term.name))
    return f"?{name}" if isinstance(term, PddlVariable) else name


def _atom(atom: Any) -> Atom:
    if not isinstance(atom, PddlAtom):
        raise DomainError(f"expected an atom, got {atom}: {SUBSET}")
    return Atom(decode_name(str(atom.name)), tuple(_term(t) for t in atom.terms))


def _literal(formula: Any) -> Atom | Not:
    if isinstance(formula, PddlNot):
        return Not(_atom(formula.argument))
    return _atom(formula)


def conjunction(formula: Any) -> And:
    if formula is None or (isinstance(formula, PddlOr) and not formula.operands):
        return And()
    if isinstance(formula, PddlAnd):
        return And(*(_literal(op) for op in formula.operands))
    return And(_literal(formula))


def params(variables: Iterable[Any]) -> tuple[tuple[str, str], ...]:
    return tuple((f"?{decode_name(str(v.name))}", _type_of(v.type_tags)) for v in variables)


def _requirements(reqs: Iterable[Any]) -> frozenset[str] | None:
    words = frozenset(":" + str(r.value) for r in reqs)
    return words or None


def to_domain(d: PddlDomain) -> Domain:
    types = tuple(
        Type(decode_name(str(n)), None if p is None else decode_name(str(p))) for n, p in d.types.items()
    )
    predicates = tuple(Predicate(decode_name(str(p.name)), params(p.terms)) for p in d.predicates)
    actions = tuple(
        Action(decode_name(str(a.name)), params(a.parameters), conjunction(a.precondition), conjunction(a.effect))
        for a in d.actions
    )
    return Domain(decode_name(str(d.name)), types, predicates, actions, _requirements(d.requirements))


def to_problem(p: PddlProblem) -> Problem:
    objects = tuple((decode_name(str(o.name)), _type_of(o.type_tags)) for o in p.objects)
    init = frozenset(_atom(a) for a in p.init)
    return Problem(decode_name(str(p.name)), decode_name(str(p.domain_name)), objects, init, conjunction(p.goal))
