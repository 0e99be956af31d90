"""Every relative link of README.md and of the pages under docs/ points to a file that exists,
and a link to a heading (`page.md#heading`) to a heading the page has: a dead link is caught
here without mkdocs (`.ci/run` builds the site with `mkdocs build --strict` as well)."""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```|~~~)")


def pages() -> list[Path]:
    # docs/engine is the engine's own notes (sandbox/engine/docs), linked into the site
    return [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))


def prose(text: str, inline: bool = True) -> str:
    """The text outside code: fenced and indented blocks dropped, and inline code too."""
    out, fenced = [], False
    for line in text.split("\n"):
        if FENCE.match(line.strip()):
            fenced = not fenced
            continue
        if fenced or line.startswith("    ") and not line.lstrip().startswith(("-", "*")):
            continue
        out.append(re.sub(r"`[^`]*`", "", line) if inline else line)
    return "\n".join(out)


def links(text: str) -> list[str]:
    return [
        t for t in LINK.findall(prose(text)) if not re.match(r"^[a-z][a-z0-9+.-]*:", t)
    ]  # not http:, mailto:, ...


def slug(heading: str) -> str:
    """Python-Markdown's toc slug (what mkdocs anchors a heading by)."""
    text = re.sub(r"`([^`]*)`", r"\1", heading)
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def anchors(path: Path) -> set[str]:
    heads = re.findall(r"^#{1,6}\s+(.*?)\s*$", prose(path.read_text(), inline=False), flags=re.M)
    return {slug(h) for h in heads}


def dead_links(path: Path) -> list[str]:
    dead = []
    for target in links(path.read_text()):
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        if not dest.exists():
            dead.append(f"{target} (no file {dest})")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            dead.append(f"{target} (no heading #{anchor} in {dest.name})")
    return dead


def test_every_relative_link_points_to_a_file_that_exists():
    found = {p: links(p.read_text()) for p in pages()}
    # the README links each reference page; the check reads them (not an empty pass)
    assert len(found[ROOT / "README.md"]) >= 15
    assert {"docs/testing.md", "docs/verification.md", "scenarios/earth_dam.png"} <= set(
        found[ROOT / "README.md"]
    )
    problems = [f"{p.relative_to(ROOT)}: {d}" for p in found for d in dead_links(p)]
    assert not problems, "\n".join(problems)


def test_the_checker_finds_a_dead_link_and_a_dead_anchor(tmp_path):
    page = tmp_path / "p.md"
    (tmp_path / "there.md").write_text("# A heading: `with code`\n")
    page.write_text(
        "[ok](there.md#a-heading-with-code) [gone](missing.md) "
        "[no anchor](there.md#elsewhere) [web](https://example.org/x.md)\n"
        "`[in code](nothing.md)`\n\n    [indented code](nothing.md)\n"
    )
    dead = dead_links(page)
    assert len(dead) == 2 and dead[0].startswith("missing.md") and "#elsewhere" in dead[1]


def test_the_readmes_two_commands_and_the_extras_the_fast_tier_needs():
    """README.md opens with exactly two commands; the second installs every extra whose
    packages the fast tier imports (test: pytest and its plugins; notebook: the Jupyter tests,
    which would otherwise be skipped) and runs pytest."""
    lines = (ROOT / "README.md").read_text().split("\n")
    block = [ln for ln in lines[1:6] if ln.startswith("    ")]
    assert len(block) == 2 and lines[1] == "" and lines[4] == "", lines[:6]
    assert "sandbox run" in block[0]
    m = re.search(r"pip install -e '\.\[([a-z_,]+)\]'", block[1])
    assert m and block[1].rstrip().endswith("-m pytest"), block[1]
    assert {"test", "notebook"} <= set(m.group(1).split(",")), block[1]
