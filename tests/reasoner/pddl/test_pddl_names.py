"""The reversible name mapping for the strict ``pddl`` parser."""

from __future__ import annotations

import random

import pytest

from reasoner.pddl.names import decode_in, decode_name, encode_name, is_strict, map_text, name_problem, position_of

PAPER_NAMES = [
    "_object", "_squeeze_bottle", "_object.pick", "_dispenser.serve", "_shear.cut",
    "small_bottle", "right_arm", "not-free", "a.b.c", "_", "x_u", "x_d", "u_object", "object_",
    "on", "x-y", "_x-y.z_",
]


@pytest.mark.parametrize("name", PAPER_NAMES)
def test_round_trip_and_strict(name: str) -> None:
    encoded = encode_name(name)
    assert is_strict(encoded)
    assert decode_name(encoded) == name


@pytest.mark.parametrize("name", ["small_bottle", "on", "not-free", "x_u"])
def test_strict_names_stay(name: str) -> None:
    assert encode_name(name) == name


def test_injective_on_random_names() -> None:
    rng = random.Random(7)
    alphabet = "ab_.-u"
    names = set()
    while len(names) < 3000:
        n = rng.choice("ab_") + "".join(rng.choice(alphabet) for _ in range(rng.randint(0, 6)))
        if name_problem(n) is None:
            names.add(n)
    encoded = {encode_name(n) for n in names}
    assert len(encoded) == len(names)
    assert all(decode_name(encode_name(n)) == n for n in names)
    assert all(is_strict(e) for e in encoded)


def test_decode_rejects_broken_encoding() -> None:
    with pytest.raises(ValueError, match="not an encoded name"):
        decode_name("x--_q")


@pytest.mark.parametrize(
    ("name", "problem"),
    [
        ("Bottle", "uppercase"),
        ("a--b", "reserved"),
        ("1abc", "invalid name"),
        ("and", "keyword"),
        ("object", "keyword"),
        ("", "empty"),
    ],
)
def test_invalid_names(name: str, problem: str) -> None:
    message = name_problem(name)
    assert message is not None and problem in message


def test_map_text_positions() -> None:
    text = "(:action _object.pick\n  :parameters (?o - _object)) ; _comment.stays\n(on ?o)"
    tmap = map_text(text)
    assert "_object" not in tmap.encoded.split(";")[0]
    assert "; _comment.stays" in tmap.encoded
    assert tmap.encoded.count("\n") == text.count("\n")
    for token in ["_object.pick", "?o", "_object)", "(on"]:
        original = text.index(token)
        encoded_token = token.replace("_object.pick", encode_name("_object.pick")).replace("_object", encode_name("_object"))
        encoded = tmap.encoded.index(encoded_token)
        assert tmap.original_offset(encoded) == original
        line, column = position_of(tmap.encoded, encoded)
        assert tmap.original_position(line, column) == position_of(text, original)


def test_decode_in_messages() -> None:
    assert decode_in(f"type '{encode_name('_tray')}' unknown") == "type '_tray' unknown"
