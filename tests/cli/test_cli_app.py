"""The click group itself: the table of lazily imported commands, the help pages and shell completion."""

from __future__ import annotations

import importlib

from cli_run import run
from click.testing import CliRunner

from reasoner.cli import app
from reasoner.cli.common import COMMANDS


def test_every_command_is_in_the_table_and_defined_by_its_module() -> None:
    for module in set(COMMANDS.values()):
        importlib.import_module(f"reasoner.cli.{module}")
    assert sorted(app.commands) == sorted(COMMANDS)  # nothing registered that the group would not list
    for name, module in COMMANDS.items():
        assert app.commands[name].callback.__module__ == f"reasoner.cli.{module}", name  # type: ignore[union-attr]


def test_group_help_lists_every_command_by_topic_with_its_first_sentence() -> None:
    out, _ = run("--help")
    listed = [line.split()[0] for line in out.split("Commands:\n")[1].splitlines() if line[:3].strip()]
    assert listed == list(COMMANDS)
    flat = " ".join(out.split())
    assert "--kb TEXT" in flat and "[env var: PRAGMATA_KB]" in flat and "-q, --quiet" in flat
    assert "plan Find a symbolic plan for the goal; print it as the paper writes it. lint" in flat  # not cut


def test_run_help_shows_arguments_defaults_and_ranges() -> None:
    out, _ = run("run", "--help")
    assert out.startswith("Usage: pragmata run [OPTIONS] SCENE\n")
    flat = " ".join(out.split())
    assert "SCENE Scene file (YAML), e.g. scenes/pick_and_place.yaml" in flat
    assert "--seed INTEGER RANGE" in flat and "[default: 0; x>=0]" in flat
    assert "[default: pyperplan]" in flat and "-O, --ontology PATH" in flat
    assert "--no-execute Ground only" in flat  # a flag: no value, no default shown


def test_no_arguments_prints_the_help_as_a_usage_error() -> None:
    res = CliRunner().invoke(app, [])
    assert res.exit_code == 2 and "Commands:" in res.stderr


def test_shell_completion_of_commands_options_and_choices() -> None:
    def complete(words: str) -> list[str]:
        env = {"_PRAGMATA_COMPLETE": "bash_complete", "COMP_WORDS": words, "COMP_CWORD": str(len(words.split()) - 1
                                                                                            + words.endswith(" "))}
        res = CliRunner().invoke(app, [], env=env, prog_name="pragmata")
        assert res.exit_code == 0, res.stderr
        return res.stdout.splitlines()

    assert complete("pragmata qu") == ["plain,query"]
    assert complete("pragmata run --max-re") == ["plain,--max-replans", "plain,--max-recoveries"]
    assert complete("pragmata query --format ")[:2] == ["plain,table", "plain,json"]
    assert complete("pragmata plan ") == ["file,"]  # the scene: the shell completes file names
