"""Docs that cannot rot: README.md and docs/ run, link and stay short (docs/development.md,
"Documentation that cannot rot").

- every ```sh block preceded by the line `<!-- runnable -->` runs (bash, set -e) in a temporary
  folder holding data_synthetic/ and examples/, a page's blocks in order in one folder; exit 0,
  and every output it names (after -o, and any out/... path) exists afterwards;
- every ```python block runs in a fresh interpreter in such a folder;
- README.md has at most 250 lines; every relative link (and #anchor) resolves;
- docs/python-api.md is what tools/api_docs.py writes.
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOCS = os.path.join(REPO, "docs")
PAGES = [os.path.join(REPO, "README.md")] + sorted(
    os.path.join(DOCS, name) for name in os.listdir(DOCS) if name.endswith(".md"))
MARKER = "<!-- runnable -->"
FENCE = re.compile(r"^```(\S*)[^\n]*\n(.*?)^```\s*$", re.M | re.S)


def blocks(path):
    """[(language, code, runnable)] of the page's fenced blocks, in order."""
    text = open(path, encoding="utf-8").read()
    found = []
    for m in FENCE.finditer(text):
        before = text[:m.start()].rstrip("\n").rsplit("\n", 1)[-1].strip()
        found.append((m.group(1), m.group(2), before == MARKER))
    return found


def name(path):
    return os.path.relpath(path, REPO)


def workspace(tmp_path):
    """A folder with the bundled inputs and the examples, and the environment to run in."""
    for folder in ("data_synthetic", "examples"):
        shutil.copytree(os.path.join(REPO, folder), tmp_path / folder,
                        ignore=shutil.ignore_patterns("out", "__pycache__"))
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    return env


def named_outputs(code):
    """The outputs a shell block names: the word after -o/--output, and out/... paths."""
    outputs = []
    for line in code.splitlines():
        line = line.split(" #", 1)[0]
        words = shlex.split(line) if line.strip() else []
        for i, word in enumerate(words):
            if word in ("-o", "--output") and i + 1 < len(words):
                outputs.append(words[i + 1])
            elif word.startswith("out/"):
                outputs.append(word)
    return outputs


RUNNABLE = [p for p in PAGES if any(lang == "sh" and run for lang, _, run in blocks(p))]
PYTHON = [(p, i) for p in PAGES for i, (lang, _, _) in enumerate(blocks(p)) if lang == "python"]


def test_there_are_runnable_blocks():
    assert os.path.join(REPO, "README.md") in RUNNABLE
    assert PYTHON


@pytest.mark.parametrize("page", RUNNABLE, ids=[name(p) for p in RUNNABLE])
def test_runnable_sh_blocks(page, tmp_path):
    env = workspace(tmp_path)
    for lang, code, runnable in blocks(page):
        if lang != "sh" or not runnable:
            continue
        r = subprocess.run(["bash", "-e", "-c", code], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"{name(page)}: this block failed ({r.returncode}):\n{code}\n{r.stderr[-3000:]}"
        missing = [p for p in named_outputs(code) if not os.path.exists(tmp_path / p)]
        assert not missing, f"{name(page)}: the block ran but did not make {missing}:\n{code}"


@pytest.mark.parametrize("page,index", PYTHON, ids=[f"{name(p)}-{i}" for p, i in PYTHON])
def test_python_blocks(page, index, tmp_path):
    env = workspace(tmp_path)
    (tmp_path / "out").mkdir()
    code = blocks(page)[index][1]
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{name(page)}: python block {index} failed:\n{r.stderr[-3000:]}"


def test_readme_is_short():
    with open(os.path.join(REPO, "README.md"), encoding="utf-8") as f:
        assert len(f.read().splitlines()) <= 250


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path):
    text = FENCE.sub("", open(path, encoding="utf-8").read())
    return {slug(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", text, re.M)}


def test_relative_links_resolve():
    broken = []
    for page in PAGES:
        text = FENCE.sub("", open(page, encoding="utf-8").read())
        text = re.sub(r"`[^`\n]*`", "", text)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            full = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
            if not os.path.exists(full):
                broken.append(f"{name(page)}: {target}")
            elif anchor and full.endswith(".md") and anchor not in anchors(full):
                broken.append(f"{name(page)}: {target} (no such heading)")
    assert not broken, "broken links:\n" + "\n".join(broken)


def test_python_api_page_is_current():
    r = subprocess.run([sys.executable, os.path.join(REPO, "tools", "api_docs.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_ci_runs_the_readme_test_command():
    """.ci/run runs exactly the README's second command's install and test."""
    readme = open(os.path.join(REPO, "README.md"), encoding="utf-8").read()
    second = [code for lang, code, _ in blocks(os.path.join(REPO, "README.md")) if lang == "sh"][1]
    assert 'pip install ".[test]" && pytest -q' in second
    ci = open(os.path.join(REPO, ".ci", "run"), encoding="utf-8").read()
    assert 'pip install -q ".[test]" && pytest -q' in ci
    assert "pip install . && envbake bake data_synthetic/sky_sun.hdr" in readme
