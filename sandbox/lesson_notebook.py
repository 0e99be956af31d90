"""`sandbox lesson N --notebook DIR [--quick]`: a lesson as a Jupyter notebook, DIR/NN_name.ipynb.

The notebook holds no copy of the lesson: its cells call sandbox.notebook.LessonBook, which
loads the lesson from its own file (lessons/NN_name.py, as `sandbox lesson N` does) and runs it
through lesson.execute, so the notebook and the script measure and say the same. The goal and
the question are written as markdown from the lesson's text; the prediction is a choice widget
(a markdown list where ipywidgets is not installed), the runs show progress bars, the
comparison video and the plots are shown inline, then the measured findings, the explanation
and the next step, each made from what was measured. It runs top to bottom on a fresh kernel.

Writing needs nothing beyond the core install (the file is nbformat 4 JSON written here);
running it needs Jupyter (`pip install -e '.[notebook]'`; docs/jupyter.md).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from sandbox.atomic import write_text

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def _md(text: str) -> dict:
    return {"cell_type": "markdown", "metadata": {}, "source": _lines(text)}


def _code(text: str) -> dict:
    return {
        "cell_type": "code",
        "metadata": {},
        "execution_count": None,
        "outputs": [],
        "source": _lines(text),
    }


def _lines(text: str) -> list[str]:
    rows = text.strip("\n").split("\n")
    return [r + "\n" for r in rows[:-1]] + rows[-1:]


def _para(text: str) -> str:
    return " ".join(text.split())


def notebook(lesson, quick: bool, arch: str = "cpu", out: str | None = None) -> dict:
    """The notebook of `lesson` (a lesson.Lesson) as a dict of nbformat 4."""
    args = [str(lesson.number), f"quick={quick}"]
    if arch != "cpu":
        args.append(f"arch={arch!r}")
    if out is not None:
        args.append(f"out={out!r}")
    flag = " --quick" if quick else ""
    size = (
        "the small size (`quick=True`: a coarser grid, a shorter run)"
        if quick
        else "full size (`quick=False`; `quick=True` runs it small, in seconds)"
    )
    cells = [
        _md(
            f"# Lesson {lesson.number}: {lesson.title}\n\n"
            f"The lesson `sandbox lesson {lesson.number}` runs, from its own file "
            f"`lessons/{lesson.slug}.py`, at {size}. Run the cells top to bottom "
            f"(Run > Run All Cells); written by `sandbox lesson {lesson.number} --notebook "
            f"DIR{flag}`.\n\n**Goal.** {_para(lesson.goal)}"
        ),
        _code(f"from sandbox.notebook import LessonBook\n\nbook = LessonBook({', '.join(args)})"),
        _md(f"## Predict\n\n{_para(lesson.question)}\n\nChoose your answer before the runs:"),
        _code("book.predict()"),
        _md("## Run\n\nEach run of the lesson with its progress bar; the files go to `book.out`."),
        _code("book.run()"),
        _md("## Observe\n\nThe comparison, side by side, and the lesson's plots:"),
        _code("book.show_videos()"),
        _code("book.show_plots()"),
        _md(
            "## Measured\n\nWhat the runs measured, and each finding: whether it agrees with "
            "what the lesson teaches (where it does not, the sentence says what was measured)."
        ),
        _code("book.show_findings()"),
        _md("## Explain"),
        _code("book.explain()"),
        _md("## Try next"),
        _code("book.next_step()"),
    ]
    for i, cell in enumerate(cells):
        cell["id"] = f"{lesson.slug}-{i}"
    return {
        "nbformat": 4,
        "nbformat_minor": 5,
        "cells": cells,
        "metadata": {
            "kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"},
            "language_info": {"name": "python"},
            "sandbox": {"lesson": lesson.slug, "quick": quick},
        },
    }


def notebook_path(folder: Path, lesson) -> Path:
    return Path(folder) / f"{lesson.slug}.ipynb"


def write_notebooks(
    lessons, folder: Path, quick: bool, arch: str = "cpu", out: str | None = None
) -> int:
    """Write each lesson's notebook into `folder`; the exit code (2 for a folder that cannot be
    made, said in one line)."""
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(
            f"--notebook {folder}: expected a folder that can be written, found: {exc.strerror}",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    for les in lessons:
        path = notebook_path(folder, les)
        write_text(path, json.dumps(notebook(les, quick, arch, out), indent=1) + "\n")
        print(f"-> {path}")
    return EXIT_OK
