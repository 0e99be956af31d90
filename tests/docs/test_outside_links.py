"""Nothing a user reads points outside the repository: no Markdown link or relative path that
climbs out of it, no absolute path of a machine's checkout, and no mention of the design notes
the project was built from (they are not shipped; the theory is docs/theory/). Checked over the
pages (README.md, CHANGELOG.md, docs/), the scenes, the lessons, the package's code, docstrings,
comments and data, and the tests."""

from __future__ import annotations

import os
import re
from pathlib import Path

from tests.docs.test_docs import links

ROOT = Path(__file__).resolve().parents[2]
# the design notes, by name, and where they lived
DESIGN = re.compile(
    r"\b(?:physics|architecture|performance)\.md\b|shared/design|\.\./shared\b", re.IGNORECASE
)
# an absolute path into a machine's checkout or home (a run's outputs under /tmp are allowed)
ABSOLUTE = re.compile(r"(?<![\w.~/-])/(?:work|home|root|Users|mnt|srv)/[\w.-]")
# a relative path that climbs: ../ once or more, then what it names
CLIMB = re.compile(r"(?<![\w./-])((?:\.\./)+[\w.\-/]*)")
TEXT = (".md", ".py", ".yaml", ".yml", ".csv", ".json", ".txt", ".toml", ".cfg")


def user_files() -> list[Path]:
    """The files a user reads, each by the path it is read at (docs/engine is a link to
    sandbox/engine/docs: its pages are read at both places, and their links resolve from each)."""
    files = [ROOT / "README.md", ROOT / "CHANGELOG.md"]
    for top in ("docs", "scenarios", "lessons", "sandbox", "tests"):
        for folder, dirs, names in os.walk(ROOT / top, followlinks=True):
            dirs[:] = [d for d in dirs if d != "__pycache__" and not d.startswith(".")]
            files += [Path(folder) / n for n in sorted(names) if n.endswith(TEXT)]
    return [f for f in files if f.exists() and f.resolve() != Path(__file__).resolve()]


def problems(path: Path, root: Path = ROOT) -> list[str]:
    text = path.read_text(encoding="utf-8", errors="replace")
    here = os.path.dirname(os.path.abspath(path))  # the folder it is read in, links not resolved
    found = []
    for n, line in enumerate(text.split("\n"), 1):
        for m in DESIGN.finditer(line):
            found.append(f"{n}: names a design note outside the repository: {m.group(0)!r}")
        for m in ABSOLUTE.finditer(line):
            found.append(
                f"{n}: an absolute path outside the repository: {line[m.start() :][:60]!r}"
            )
        for m in CLIMB.finditer(line):
            if not _inside(root, os.path.join(here, m.group(1))):
                found.append(f"{n}: a relative path that leaves the repository: {m.group(1)!r}")
    if path.suffix == ".md":
        for target in links(text):
            file = target.partition("#")[0]
            if file.startswith("/"):
                found.append(f"an absolute link: {target!r}")
            elif (
                file and not file.startswith("../") and not _inside(root, os.path.join(here, file))
            ):
                # (one that starts with ../ is the line's climbing path, found above)
                found.append(f"a link that leaves the repository: {target!r}")
    return found


def _inside(root: Path, path: str) -> bool:
    r = os.path.normpath(root)
    return os.path.commonpath([r, os.path.normpath(path)]) == r


def test_nothing_a_user_reads_points_outside_the_repository():
    files = user_files()
    # the check reads the pages, the scenes, the lessons and the package (not an empty pass)
    names = {f.relative_to(ROOT).as_posix() for f in files}
    assert {"README.md", "docs/theory/index.md", "docs/engine/model.md"} <= names
    assert {"sandbox/engine/docs/model.md", "sandbox/data/verification.yaml"} <= names
    assert any(n.startswith("scenarios/") for n in names)
    assert any(n.startswith("lessons/") for n in names)
    found = [f"{f.relative_to(ROOT)}:{p}" for f in files for p in problems(f)]
    assert not found, "\n".join(found)


def test_the_check_finds_each_kind_of_outside_reference(tmp_path):
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    (repo / "docs" / "there.md").write_text("# There\n")
    page = repo / "docs" / "p.md"
    page.write_text(
        "[in](there.md) [up and back](../docs/there.md) [web](https://example.org/a.md)\n"
        "[out](../../elsewhere.md) [abs](/etc/x.md)\n"
        "See physics.md section 4, and the notes in shared/design.\n"
        "Written at /work/main/docs.\n"
    )
    code = repo / "mod.py"
    code.write_text('"""The layout (architecture.md)."""\n# data in ../outside/file.csv\nX = 1\n')
    found = problems(page, repo)
    assert len(found) == 5, found
    assert any("physics.md" in f for f in found) and any("shared/design" in f for f in found)
    assert any("/work/main" in f for f in found) and any("../../elsewhere.md" in f for f in found)
    assert any("absolute link" in f for f in found)
    found = problems(code, repo)
    assert len(found) == 2 and "architecture.md" in found[0] and "../outside" in found[1], found
