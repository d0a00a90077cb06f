"""A sweep's plots (success rate; wall time with its spread over seeds; per problem and robot) and an HTML page.

A sweep with experience also gets ``learning.png``: the attempts of each run
against how many runs of its chain came before it, one line per chain
(problem, robot, settings), failed runs marked with a cross.

Needs matplotlib (the ``films`` extra); drawn with the Agg backend (no display).
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Sequence

from .results import SUMMARY_HEAD, groups, summary_rows
from .task import Row

__all__ = ["learning_chains", "write_html", "write_pages", "write_plots"]


def write_plots(rows: Sequence[Row], folder: Path) -> list[Path]:
    """``success.png`` and ``time.png`` in ``folder``; the files written.

    :raises ModuleNotFoundError: without matplotlib
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by = groups(rows)
    problems = list(dict.fromkeys(p for p, _ in by))
    robots = list(dict.fromkeys(r for _, r in by))
    width = 0.8 / max(len(robots), 1)
    out = []
    fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(problems) * max(1, len(robots)) / 2 + 2), 3.5))
    for i, robot in enumerate(robots):
        xs = [j + i * width for j, p in enumerate(problems) if (p, robot) in by]
        rates = [sum(r.success for r in by[(p, robot)]) / len(by[(p, robot)]) for p in problems if (p, robot) in by]
        ax.bar(xs, rates, width, label=robot or "the scene's robot")
    ax.set_xticks([j + width * (len(robots) - 1) / 2 for j in range(len(problems))], problems, rotation=25,
                  ha="right", fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.legend()
    fig.tight_layout()
    out.append(folder / "success.png")
    fig.savefig(out[-1], dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(max(4.0, 0.9 * len(by) + 2), 3.5))
    labels = [f"{p}\n{r}" for p, r in by]
    ax.boxplot([[r.wall for r in rs] for rs in by.values()], showfliers=True)
    ax.set_xticks(range(1, len(labels) + 1), [l.replace("\n", " / ") for l in labels], fontsize=8, rotation=25,
                  ha="right")
    ax.set_ylabel("wall time per run (s)")
    ax.set_title("spread over seeds", fontsize=9)
    fig.tight_layout()
    out.append(folder / "time.png")
    fig.savefig(out[-1], dpi=100)
    plt.close(fig)
    chains = learning_chains(rows)
    if chains:
        fig, ax = plt.subplots(figsize=(6.0, 3.5))
        for (problem, robot, settings), rs in chains.items():
            label = f"{problem} / {robot}" + ("" if settings == "{}" else f" {settings}")
            line, = ax.plot([r.prior_runs for r in rs], [r.attempts for r in rs], marker="o", label=label)
            bad = [r for r in rs if not r.success]
            if bad:
                ax.plot([r.prior_runs for r in bad], [r.attempts for r in bad], "x", color=line.get_color(), ms=10)
        ax.set_xlabel("runs of the chain before this one (their experience and failure facts)")
        ax.set_ylabel("attempts")
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=7)
        fig.tight_layout()
        out.append(folder / "learning.png")
        fig.savefig(out[-1], dpi=100)
        plt.close(fig)
    return out


def learning_chains(rows: Sequence[Row]) -> dict[tuple[str, str, str], list[Row]]:
    """The rows of a sweep with experience by chain (problem, robot, settings), in chain order; empty when no
    run started from another's learning."""
    if not any(r.prior_runs for r in rows):
        return {}
    out: dict[tuple[str, str, str], list[Row]] = {}
    for r in rows:
        out.setdefault((r.problem, r.robot, r.settings), []).append(r)
    return {k: sorted(rs, key=lambda r: r.prior_runs) for k, rs in out.items()}


def write_html(rows: Sequence[Row], folder: Path, images: Sequence[Path]) -> Path:
    """``index.html`` in ``folder``: the summary table, the plots and a link to the full table."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in SUMMARY_HEAD)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>"
                   for cells in summary_rows(rows))
    failed = "".join(f"<li>{html.escape(f'{r.problem} ({r.robot}) seed {r.seed}: {r.why}')}</li>"
                     for r in rows if not r.success)
    chains = learning_chains(rows)
    learning = "".join(f"<tr><td>{html.escape(f'{p} / {r}' + ('' if st == '{}' else f' {st}'))}</td><td>"
                       + html.escape(", ".join(f"{x.attempts}{'' if x.success else ' (failed)'}" for x in rs))
                       + "</td></tr>" for (p, r, st), rs in chains.items())
    imgs = "".join(f'<p><img src="{html.escape(p.name)}" alt="{html.escape(p.stem)}"></p>' for p in images)
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>pragmata sweep</title>"
            "<style>table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px}</style></head><body>"
            f"<h1>pragmata sweep: {len(rows)} runs, {sum(not r.success for r in rows)} failed</h1>"
            f"<table><tr>{head}</tr>{body}</table>{imgs}"
            + (f"<h2>Learning across runs</h2><table><tr><th>chain</th><th>attempts per run, in chain order</th></tr>"
               f"{learning}</table><p>What every chain learned, merged: <a href=\"learned.nq\">learned.nq</a>.</p>"
               if learning else "")
            + (f"<h2>Failed runs</h2><ul>{failed}</ul>" if failed else "")
            + '<p>Every run: <a href="results.csv">results.csv</a>; traces in traces/.</p></body></html>')
    path = folder / "index.html"
    path.write_text(page, encoding="utf-8")
    return path


def write_pages(rows: Sequence[Row], folder: Path) -> tuple[list[Path], str]:
    """The plots (if matplotlib is installed) and the page; the files, and why there are no plots (or ``""``)."""
    try:
        images = write_plots(rows, folder)
        why = ""
    except ModuleNotFoundError as e:  # plots need matplotlib (the 'films' extra): the page is written anyway
        from kb import extras

        images, why = [], str(extras.from_import_error(e, "the plots") or e)
    return [*images, write_html(rows, folder, images)], why
