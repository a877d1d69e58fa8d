"""The documentation runs: every fenced ```python block of README.md and docs/**/*.md is
executed, each page's blocks in order in one namespace, in a temporary folder; and the
site builds with ``mkdocs build --strict``.

A block opts out only with ``<!-- no-run -->`` on the line before its fence (blank lines
between are allowed), for examples that need a cluster or a full-size run.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NO_RUN = "<!-- no-run -->"
FENCE = re.compile(r"^(`{3,}|~{3,})\s*([\w+-]*)")


@dataclass
class Block:
    """One fenced code block: its language, first line of code (1-based), code and
    whether it opted out."""

    language: str
    line: int
    code: str
    run: bool


def blocks(text: str) -> list[Block]:
    """The fenced code blocks of a Markdown text, in order."""
    lines = text.splitlines()
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, language = m.group(1), m.group(2).lower()
        previous = next((s.strip() for s in reversed(lines[:i]) if s.strip()), "")
        start = i + 1
        i += 1
        while i < len(lines) and not lines[i].startswith(fence):
            i += 1
        out.append(Block(language, start + 1, "\n".join(lines[start:i]), previous != NO_RUN))
        i += 1
    return out


def pages() -> list[Path]:
    """README.md and every page under docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def python_pages() -> list[Path]:
    return [p for p in pages() if any(b.language == "python" for b in blocks(p.read_text()))]


def test_fences_are_parsed() -> None:
    text = "x\n```python\na = 1\n```\n<!-- no-run -->\n\n```python\nb = 2\n```\n```bash\nls\n```\n"
    found = blocks(text)
    assert [(b.language, b.line, b.code, b.run) for b in found] == [
        ("python", 3, "a = 1", True),
        ("python", 8, "b = 2", False),
        ("bash", 11, "ls", True),
    ]


def test_the_pages_have_examples() -> None:
    names = {p.relative_to(ROOT).as_posix() for p in python_pages()}
    assert {"README.md", "docs/tutorial.md"} <= names, names


@pytest.mark.parametrize("page", python_pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_page_examples_run(page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs the page's Python blocks in order in one namespace, in a temporary folder
    (with ``cases/`` linked into it, as in a checkout). A failure's traceback names the
    page and its line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    (tmp_path / "cases").symlink_to(ROOT / "cases")
    namespace: dict[str, object] = {"__name__": "__docs__"}
    rel = page.relative_to(ROOT).as_posix()
    ran = 0
    for block in blocks(page.read_text()):
        if block.language != "python" or not block.run:
            continue
        # padded so that the traceback's line numbers are the page's
        source = "\n" * (block.line - 1) + block.code
        exec(compile(source, rel, "exec"), namespace)  # noqa: S102 - the page's own example
        ran += 1
        plt.close("all")
    assert ran > 0, f"{rel}: every Python block opted out"


def test_readme_is_short_and_starts_with_the_two_commands() -> None:
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) < 150, len(lines)
    first = blocks("\n".join(lines[:8]))[0]
    commands = first.code.splitlines()
    assert first.language == "bash" and len(commands) == 2, commands
    assert "pip install ." in commands[0] and "cases/" in commands[0]
    assert commands[1] == "bash scripts/test.sh"


@pytest.mark.parametrize("page", pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_pages_cite_no_missing_files_or_machine_paths(page: Path) -> None:
    text = page.read_text()
    # (machine folders and the word for a sitting of work, bracketed so that this line
    # does not match itself)
    for pattern in (r"SPEC\.md", r"DESIGN\.md", r"/w[o]rk/", r"/t[m]p/", r"\bsess[i]on\b"):
        assert not re.search(pattern, text), f"{page.name}: {pattern}"


def test_site_builds_strictly(tmp_path: Path) -> None:
    if importlib.util.find_spec("mkdocs") is None:
        pytest.skip("mkdocs is not installed (pip install -r requirements-dev.txt)")
    env = os.environ | {"NO_MKDOCS_2_WARNING": "1"}
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert (tmp_path / "index.html").exists()
    assert (tmp_path / "api" / "index.html").exists()
