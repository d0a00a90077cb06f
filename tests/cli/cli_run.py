"""Run ``pragmata`` in-process for the CLI tests and check it ended as expected."""

from __future__ import annotations

from click.testing import CliRunner

from reasoner.cli import app


def run(*args: str, code: int = 0) -> tuple[str, str]:
    """``(stdout, stderr)`` of ``pragmata *args``; asserts the exit code and that no traceback leaked."""
    res = CliRunner().invoke(app, list(args))
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    assert res.exit_code == code, (res.stdout, res.stderr)
    assert "Traceback" not in res.stdout + res.stderr
    return res.stdout, res.stderr
