"""The docs check: every page's relative links, anchors and named files resolve, and every
shell example marked runnable (a fenced block whose info string is ``sh run``) runs as shown.

Pages: README.md, docs/*.md, datasets/README.md. Runnable blocks run with ``bash -euo pipefail``
in a fresh temporary folder that holds symlinks to the repository's ``datasets``, ``target``,
``fmu`` and ``scripts`` (the committed sample, the built binary / packed FMU, the shipped model,
the helper scripts) and, beside it, ``shared`` (so
``../shared`` resolves as in the repository), with ``target/release`` and ``.venv/bin`` first on
``PATH``. So a documented command cannot rot: it is run on the committed sample, and whatever it
writes lands in the temporary folder.

A table on a page between ``<!-- generated: FILE -->`` (or ``<!-- generated: FILE (first table)
-->``) and ``<!-- end generated -->``, after a runnable block and before the next one, is what
that block writes to FILE (relative to the temporary folder; ``first table``: up to its first
blank line after a table): the check compares them line for line, so a page's results cannot
drift from what the commands give.
"""
import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "datasets" / "README.md"]
TOP_DIRS = ("core", "pipeline", "fmu", "xtask", "tests", "datasets", "docs", "scripts",
            "modelDescription", "python", "fuzz")
LINK = re.compile(r"(?<!\!)\[[^\]]*\]\(([^)\s]+)\)|!\[[^\]]*\]\(([^)\s]+)\)")
CODE_SPAN = re.compile(r"`([^`\n]+)`")
FENCE = re.compile(r"^```(.*)$")
GENERATED = re.compile(r"<!-- generated: (\S+)( \(first table\))? -->\n(.*?)\n<!-- end generated -->",
                       re.S)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def split_page(path: Path):
    """(prose lines with their numbers, fenced blocks as (info, first line number, text))."""
    prose, blocks = [], []
    lines = path.read_text(encoding="utf-8").split("\n")
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m:
            info, start, body = m.group(1).strip(), i + 1, []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            blocks.append((info, start, "\n".join(body)))
        else:
            prose.append((i + 1, lines[i]))
        i += 1
    return prose, blocks


def anchors(path: Path):
    prose, _ = split_page(path)
    return {slug(l.lstrip("#")) for _, l in prose if l.startswith("#")}


def page_id(p: Path) -> str:
    return str(p.relative_to(ROOT))


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_links_and_named_files_resolve(page):
    assert page.exists(), page
    prose, _ = split_page(page)
    problems = []
    for n, line in prose:
        for m in LINK.finditer(line):
            target = m.group(1) or m.group(2)
            if re.match(r"^[a-z]+:", target):
                continue  # an absolute URL: not checked (no network at test time)
            file_part, _, anchor = target.partition("#")
            dest = page if not file_part else (page.parent / file_part).resolve()
            if not dest.exists():
                problems.append(f"{page_id(page)}:{n}: link `{target}`: {dest} does not exist")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                problems.append(f"{page_id(page)}:{n}: link `{target}`: no heading `#{anchor}`")
        for m in CODE_SPAN.finditer(line):
            token = m.group(1).strip().rstrip(".,;:")
            if any(c in token for c in " *<>…{}|$"):
                continue  # a pattern or a command, not a file name
            if token.startswith("../shared/"):
                if SHARED.exists() and not (ROOT / token).exists():
                    problems.append(f"{page_id(page)}:{n}: `{token}` does not exist")
            elif token.split("/")[0] in TOP_DIRS and "/" in token:
                if not (ROOT / token).exists():
                    problems.append(f"{page_id(page)}:{n}: `{token}` does not exist")
    assert not problems, "\n".join(problems)


def runnable_blocks():
    for page in PAGES:
        _, blocks = split_page(page)
        for info, line, text in blocks:
            if info.split() == ["sh", "run"]:
                yield pytest.param(page, line, text, id=f"{page_id(page)}:{line}")


@pytest.mark.parametrize("page,line,text", list(runnable_blocks()))
def test_runnable_example_runs(page, line, text, tmp_path):
    if "../shared" in text and not SHARED.exists():
        pytest.skip(f"{SHARED} absent: the example reads ../shared")
    work = tmp_path / "work"
    work.mkdir()
    for name in ("datasets", "target", "fmu", "scripts"):
        (work / name).symlink_to(ROOT / name)
    if SHARED.exists():
        (tmp_path / "shared").symlink_to(SHARED)
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join(
        [str(ROOT / "target" / "release"), str(ROOT / ".venv" / "bin"), env.get("PATH", "")])
    r = subprocess.run(["bash", "-euo", "pipefail", "-c", text], cwd=work, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (
        f"{page_id(page)}:{line}: the example failed (exit {r.returncode})\n--- stdout\n"
        f"{r.stdout[-3000:]}\n--- stderr\n{r.stderr[-3000:]}")
    # The generated tables that follow this block on the page (up to the next runnable one).
    page_text = page.read_text(encoding="utf-8")
    lines = page_text.split("\n")
    after = "\n".join(lines[line:])
    nxt = after.find("```sh run")
    scope = after if nxt < 0 else after[:nxt]
    for m in GENERATED.finditer(scope):
        produced = (work / m.group(1)).read_text(encoding="utf-8").strip()
        if m.group(2):
            tables = produced.split("\n\n")
            end = next(i for i, part in enumerate(tables) if part.lstrip().startswith("|"))
            produced = "\n\n".join(tables[: end + 1])
        page_rows = m.group(3).strip().split("\n")
        want_rows = produced.split("\n")
        diff = [f"page: {a}\n  now: {b}" for a, b in zip(page_rows, want_rows) if a != b]
        assert page_rows == want_rows, (
            f"{page_id(page)}: the table generated from {m.group(1)} differs from the page "
            f"({len(page_rows)} vs {len(want_rows)} lines); paste the new one:\n" + "\n".join(diff[:5]))


def test_conventions_page_is_the_projects_conventions_file():
    """docs/conventions.md is the public copy of the conventions file the project keeps with its
    private test data (../shared/reference/CONVENTIONS.md): the page must equal it, below the
    page's own leading comment, so the two cannot drift."""
    src = SHARED / "reference" / "CONVENTIONS.md"
    if not src.exists():
        pytest.skip(f"{src} absent: nothing to compare docs/conventions.md with")
    page = (ROOT / "docs" / "conventions.md").read_text(encoding="utf-8")
    assert page.startswith("<!--"), "docs/conventions.md lost its leading comment"
    body = page.split("-->\n", 1)[1].lstrip("\n")
    assert body == src.read_text(encoding="utf-8"), (
        "docs/conventions.md differs from ../shared/reference/CONVENTIONS.md: copy the file "
        "again below the page's leading comment")
