"""The table of optional parts (:mod:`kb.extras`) agrees with ``pyproject.toml`` and the installed distributions."""

from __future__ import annotations

import importlib.metadata as md
import re
import tomllib
from pathlib import Path

import pytest

from kb import extras
from kb.errors import MissingExtraError, PragmataError

ROOT = Path(__file__).resolve().parent.parent.parent
OPTIONAL = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]


def _names(requirements: list[str]) -> set[str]:
    return {re.split(r"[<>=!~ ;\[]", r)[0].lower().replace("_", "-") for r in requirements}


def test_every_extra_of_the_table_is_in_pyproject_and_all_holds_them_all() -> None:
    assert set(extras.EXTRAS) == set(OPTIONAL) - {"all", "dev"}
    (everything,) = OPTIONAL["all"]
    assert sorted(everything.removeprefix("pragmata[").removesuffix("]").split(",")) == sorted(extras.EXTRAS)


@pytest.mark.parametrize("extra", sorted(extras.EXTRAS))
def test_what_the_table_says_an_extra_provides_comes_from_that_extra_s_distributions(extra: str) -> None:
    dists = _names(OPTIONAL[extra])
    by_module = md.packages_distributions()  # top-level module -> the installed distributions that provide it
    for name in extras.EXTRAS[extra]:
        provided_by = {d.lower().replace("_", "-") for d in by_module.get(name, [])} | {name.lower()}
        assert provided_by & dists, f"{name}: not provided by any of [{extra}] = {sorted(dists)}"


def test_a_missing_module_of_an_extra_names_the_extra_and_the_install_command() -> None:
    error = extras.from_import_error(ModuleNotFoundError("No module named 'mplib.pymp'", name="mplib.pymp"),
                                     "pragmata run")
    assert isinstance(error, MissingExtraError) and isinstance(error, PragmataError)
    assert (error.kind, error.name, error.extra) == ("missing_extra", "mplib", "sim")
    assert str(error) == ("pragmata run needs mplib, which is part of pragmata's optional 'sim' part and is not "
                          "installed: pip install 'pragmata[sim]'")
    assert extras.install_hint("example-robot-data") == " (install it with: pip install 'pragmata[robots]')"
    # a module no extra provides is a broken install, not a missing extra: the import error stays as it is
    assert extras.from_import_error(ModuleNotFoundError("No module named 'toppra'", name="toppra")) is None
    assert extras.install_hint("toppra") == ""
    with pytest.raises(KeyError):
        extras.missing("toppra")

