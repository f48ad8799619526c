"""The README and the documentation site cannot rot: the site builds in strict mode (a broken link, a missing
page or API object fails), the command-line page is the parser's own text, every command shown parses with the
parser, the API page renders every public name, and its first session (and the README's Python) runs."""

from __future__ import annotations

import importlib.util
import re
import shlex
import subprocess
import sys

import pytest

import explorer
from explorer.cli import serve
from explorer.cli.parser import build_parser
from tests.support import ROOT

DOCS = ROOT / "docs"
README = ROOT / "README.md"
PAGES = sorted(DOCS.glob("*.md"))


def cli_docs():
    spec = importlib.util.spec_from_file_location("cli_docs", ROOT / "scripts" / "cli_docs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def code_blocks(text: str) -> list[tuple[str, str]]:
    """[(language, code)] of the fenced blocks, and of the indented blocks (language '') of a page."""
    out = [(lang, code) for lang, code in re.findall(r"^```(\w*)\n(.*?)^```", text, re.M | re.S)]
    unfenced = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    out += [("", m.group(0)) for m in re.finditer(r"(?:^ {4}\S.*\n)+", unfenced, re.M)]
    return out


def shown_commands(text: str) -> list[str]:
    """Every command a block shows that runs the explorer: `explorer ...`, `python -m explorer ...`,
    `python launch.py ...` (also after `&&`); comments dropped."""
    cmds = []
    for lang, code in code_blocks(text):
        if lang not in ("", "bash", "sh", "console"):
            continue
        for line in code.splitlines():
            for part in line.split("&&"):
                part = part.split(" #")[0].strip()
                if re.match(r"^(explorer|python -m explorer|python launch\.py)( |$)", part):
                    cmds.append(part)
    return cmds


def parse(cmd: str):
    """The command parsed by the parser that would run it (argparse's exit or our InputError if it does not)."""
    words = shlex.split(cmd)
    if words[:2] == ["python", "launch.py"]:
        return serve.build_parser().parse_args(words[2:])
    rest = words[1:] if words[0] == "explorer" else words[3:]
    if rest[:1] == ["serve"]:
        return serve.build_parser().parse_args(rest[1:])
    return build_parser().parse_args(rest)


def test_the_site_builds_in_strict_mode(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                       cwd=ROOT, capture_output=True, text=True, timeout=300, env={"NO_MKDOCS_2_WARNING": "1",
                                                                               **__import__("os").environ})
    assert r.returncode == 0, r.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    missing = [n for n in explorer.__all__ if f'id="explorer.{n}"' not in api]
    assert missing == [], f"the API page renders no entry for {missing}"
    assert (tmp_path / "site" / "cli" / "index.html").exists() and (tmp_path / "site" / "contributions" / "index.html").exists()


def test_the_command_line_page_is_the_parsers_own():
    assert (DOCS / "cli.md").read_text() == cli_docs().page(), "run: python scripts/cli_docs.py"


def test_every_subcommand_has_an_example_on_the_command_line_page_and_it_parses():
    mod = cli_docs()
    names = list(mod.subcommands(build_parser("explorer")))
    assert sorted(mod.EXAMPLES) == sorted(names)
    for name, example in mod.EXAMPLES.items():
        assert parse(f"explorer {example}") is not None, name


@pytest.mark.parametrize("page", [README, *PAGES], ids=lambda p: p.name)
def test_every_command_shown_parses(page):
    cmds = shown_commands(page.read_text())
    for cmd in cmds:
        try:
            parse(cmd)
        except SystemExit as e:
            pytest.fail(f"{page.name}: {cmd!r} does not parse (exit {e.code})")
        except explorer.InputError as e:
            pytest.fail(f"{page.name}: {cmd!r} does not parse: {e}")


def test_the_readme_and_the_getting_started_page_show_commands():
    assert len(shown_commands(README.read_text())) >= 3
    assert len(shown_commands((DOCS / "getting-started.md").read_text())) >= 4


def test_the_api_page_renders_every_public_name_and_only_those():
    shown = re.findall(r"^::: explorer\.(\w+)$", (DOCS / "api.md").read_text(), re.M)
    assert sorted(shown) == sorted(explorer.__all__)


def test_the_api_pages_first_session_and_the_readmes_python_run(capsys):
    for page in (DOCS / "api.md", README):
        cells = [code for lang, code in code_blocks(page.read_text()) if lang == "python"]
        assert cells, page.name
        namespace: dict = {}
        for cell in cells:
            exec(compile(cell, f"<{page.name}>", "exec"), namespace)
    out = capsys.readouterr().out
    assert "soleus support" in out and "unknown model 'gait9999'" in out


def test_the_readme_is_short_and_its_first_section_holds_the_two_commands():
    text = README.read_text()
    assert len(text.splitlines()) <= 150
    first = text.split("## Two commands for a fresh machine", 1)[1].split("\n## ", 1)[0]
    assert [c.strip() for _, c in code_blocks(first)] == ["pip install -e . && python launch.py", "bash scripts/test.sh"]
    assert "For developers only" in first  # a teacher does not read the second as theirs
    assert not re.search(r"\bissue\s*#?\d+|#\d{1,3}\b", text, re.I)
    for link in re.findall(r"\]\(((?!https?:)[^)#]+)", text):
        assert (ROOT / link).exists(), link


def test_the_loose_notes_are_gone_and_every_page_is_in_the_nav():
    assert not (DOCS / "readme-notes").exists()
    nav = (ROOT / "mkdocs.yml").read_text()
    assert [p.name for p in PAGES if f" {p.name}" not in nav] == []
    assert "contributions.md" in nav


def test_the_tours_folder_table_is_the_panels_order():
    from explorer.app.tab import FOLDERS

    text = (DOCS / "explorer.md").read_text().split("## The folders, in the order of the three uses", 1)[1].split("\n## ", 1)[0]
    rows = [r.split("|")[1:3] for r in text.splitlines() if r.startswith("| ") and not r.startswith("| use")]
    uses, folders, use = [], [], None
    for u, f in rows:
        use = u.strip(" *") or use
        uses.append(use)
        folders.append(f.strip())
    assert folders == [f for group in FOLDERS.values() for f in group]
    assert [u for u in dict.fromkeys(uses)] == list(FOLDERS)
