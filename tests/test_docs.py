"""The docs as a reader meets them: the README's tour runs as written, printing what it
shows, and every relative link in a Markdown file of the repository resolves."""

import re
import shlex
from pathlib import Path

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```\n", re.M | re.S)
LINK = re.compile(r"\]\(([^)\s]+)\)")
GAP = "..."
"""A line of its own in shown output: lines of the real output left out here."""


def tour() -> list[tuple[str, list[str]]]:
    """Every ``$ cptlogs ...`` line of the README's unlabelled code blocks, in order, with
    the output lines shown below it."""
    steps: list[tuple[str, list[str]]] = []
    for lang, body in FENCE.findall(README.read_text(encoding="utf-8")):
        for line in body.splitlines() if lang == "" else []:
            if line.startswith("$ cptlogs "):
                steps.append((line.removeprefix("$ cptlogs "), []))
            elif steps and line.startswith("$ "):
                raise AssertionError(f"the tour runs only cptlogs commands: {line!r}")
            elif steps:
                steps[-1][1].append(line)
    return steps


def shows(shown: list[str], real: list[str]) -> bool:
    """Whether ``real`` is ``shown`` with any lines in place of each :data:`GAP` (none
    at the end unless the shown output ends with one)."""
    pattern = "".join(".*" if line == GAP else re.escape(line + "\n") for line in shown)
    return re.fullmatch(pattern, "".join(line + "\n" for line in real), re.S) is not None


@pytest.mark.parametrize(("shown", "real", "matches"), [
    (["a", "b"], ["a", "b"], True), (["a", GAP], ["a", "b", "c"], True),
    (["a", GAP, "c"], ["a", "b", "c"], True), (["a"], ["a", "b"], False),
    (["a", GAP, "c"], ["a", "b", "c", "d"], False), (["b", GAP], ["a", "b"], False),
])
def test_shown_output_matches_only_the_real_one(shown, real, matches):
    assert shows(shown, real) is matches


def test_the_readme_tour_prints_what_it_shows(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data_samples").symlink_to(ROOT / "data_samples")
    steps = tour()
    assert len(steps) >= 10 and all(s[1] for s in steps)  # every step shows its output
    runner = CliRunner()
    for command, shown in steps:
        result = runner.invoke(cli, shlex.split(command))
        assert result.exit_code == 0, (command, result.output)
        real = result.stdout.splitlines()
        assert shows(shown, real), f"cptlogs {command}\nshown:\n" + "\n".join(shown) + \
            "\nreal:\n" + result.stdout


def test_the_tour_writes_none_of_the_demo_outputs():
    demo = {"out/duck", "out/sci", "out/report.html"}
    written = {a for command, _ in tour() for a in shlex.split(command) if a.startswith("out/")}
    assert written and not written & demo


def test_the_readme_python_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data_samples").symlink_to(ROOT / "data_samples")
    (code,) = [body for lang, body in FENCE.findall(README.read_text(encoding="utf-8"))
               if lang == "python"]
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert len(scope["x"]) == len(scope["y"]) == 21_312  # one position per chem sample


def markdown_files() -> list[Path]:
    skip = {".venv", "out", ".git", "node_modules"}
    return sorted(p for p in ROOT.rglob("*.md") if not skip & set(p.relative_to(ROOT).parts)
                  and not p.relative_to(ROOT).parts[0].startswith(".venv"))  # .venv-*: others


def anchors(path: Path) -> set[str]:
    """The heading anchors GitHub gives ``path``: lower case, punctuation but hyphens
    dropped, spaces as hyphens, a repeated one suffixed ``-1``, ``-2``, ..."""
    counts: dict[str, int] = {}
    found = set()
    for line in FENCE.sub("", path.read_text(encoding="utf-8")).splitlines():
        if heading := re.match(r"#+ (.*)", line):
            slug = re.sub(r"[^\w\- ]", "", heading[1].lower()).replace(" ", "-")
            n = counts.get(slug, 0)
            found.add(slug if n == 0 else f"{slug}-{n}")
            counts[slug] = n + 1
    return found


def test_every_relative_link_in_the_markdown_files_resolves():
    broken = []
    for path in markdown_files():
        text = FENCE.sub("", path.read_text(encoding="utf-8"))
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target):
                continue
            file, _, anchor = target.partition("#")
            linked = path.parent / file if file else path
            if not linked.exists() or (anchor and linked.suffix == ".md"
                                       and anchor not in anchors(linked)):
                broken.append(f"{path.relative_to(ROOT)}: {target}")
    assert broken == []
