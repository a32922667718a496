"""The README is a short guide, and every command it shows works.

The commands are extracted from the README, not listed here, so that a command added to
it is tested without touching this file: every line of a fenced ```sh or ```bash block,
and every code span of a table row that starts with ``auvswarm `` or ``make ``. Each is
checked by what it is:

- ``make TARGET [VAR=VALUE ...]``: the target is one of the Makefile's, read from make's
  own database (``make -pRrq``; nothing is built). ``make -n`` would not do: a target
  that runs make again (``c-example``) needs files its first step writes.
- ``auvswarm ...`` in a fenced block: it runs, through the installed ``auvswarm`` script
  next to ``sys.executable``, in a temporary directory (one per block, the commands in
  the order shown, so a later one may read what an earlier one wrote), and exits 0.
  Subcommands that are long by nature (``LONG``: a campaign, a benchmark, a report, the
  code generation) are not run: the real parser must accept the whole command line, and
  ``auvswarm SUBCOMMAND --help`` must exit 0.
- ``auvswarm ...`` in a table, where it is written with placeholders (``SCENARIO``,
  ``[--out DIR]``): ``auvswarm SUBCOMMAND --help`` exits 0 and names every option the row
  shows.
- anything else in a fenced block (another program, a pipe, a redirection) fails: the
  test would not know how to check it.

Relative links must name files of the repository. The checks are checked too: they run on
a README of deliberately bad lines and must report every one (``test_checks_find_bad_lines``).
"""
from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 250
AUVSWARM = Path(sys.executable).with_name("auvswarm")

#: Subcommands whose real work takes minutes (campaigns, benchmarks, reports over many
#: runs, compiling every kernel): parsed and ``--help``-ed, not run.
LONG = frozenset({"sweep", "bench", "bench-deployed", "bench-format", "report", "codegen"})

_FENCE = re.compile(r"^```(?:sh|bash)[ \t]*\n(.*?)^```", re.M | re.S)
_CODE = re.compile(r"`([^`]+)`")
_OPTION = re.compile(r"--[a-z][a-z0-9-]*")
_LINK = re.compile(r"\]\(([^)\s]+)\)")
#: Shell syntax a command may not use: the test runs argv lists, not a shell.
_SHELL = frozenset({"|", "||", ">", ">>", "<", "&", ";"})


# --- extraction ---------------------------------------------------------------------

def block_commands(text: str) -> list[list[list[str]]]:
    """Each fenced sh/bash block's commands, as argv lists, in order (comments dropped,
    backslash continuations joined, ``a && b`` split into two)."""
    blocks = []
    for body in _FENCE.findall(text):
        commands: list[list[str]] = []
        for line in body.replace("\\\n", " ").splitlines():
            argv: list[str] = []
            for token in shlex.split(line, comments=True):
                if token == "&&":
                    commands.append(argv)
                    argv = []
                else:
                    argv.append(token)
            if argv:
                commands.append(argv)
        blocks.append([c for c in commands if c])
    return blocks


def table_commands(text: str) -> list[str]:
    """Every code span of a table row that starts with ``auvswarm `` or ``make ``."""
    out = []
    for line in text.splitlines():
        if line.lstrip().startswith("|"):
            out += [c.strip() for c in _CODE.findall(line)
                    if c.strip().startswith(("auvswarm ", "make "))]
    return out


def subcommand(argv: list[str]) -> list[str]:
    """The leading plain words after ``auvswarm`` (``report robustness``), up to the first
    placeholder, option or argument."""
    words = []
    for token in argv[1:]:
        if not re.fullmatch(r"[a-z][a-z0-9-]*", token):
            break
        words.append(token)
    return words


# --- checks: each returns None, or what is wrong -----------------------------------

def length_problem(text: str) -> str | None:
    n = len(text.splitlines())
    return None if n <= MAX_LINES else f"README has {n} lines, at most {MAX_LINES}"


def make_targets() -> set[str]:
    """The Makefile's targets, from make's own database (``make -pRrq``: nothing runs)."""
    proc = subprocess.run(["make", "-pRrq", "--no-print-directory", ":"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    targets, previous = set(), ""
    for line in proc.stdout.splitlines():
        m = re.match(r"([A-Za-z0-9][^\s:=#]*)\s*:(?!=)", line)
        if m and previous != "# Not a target:":
            targets.add(m.group(1))
        previous = line
    return targets


def check_make(argv: list[str]) -> str | None:
    goals = [a for a in argv[1:] if "=" not in a and not a.startswith("-")]
    missing = [g for g in goals if g not in make_targets()]
    if not goals or missing:
        return f"{shlex.join(argv)}: no such target in the Makefile: {', '.join(missing)}"
    return None


def _help(words: list[str]) -> tuple[str | None, str]:
    proc = subprocess.run([str(AUVSWARM), *words, "--help"], capture_output=True,
                          text=True, timeout=120)
    if proc.returncode != 0:
        return (f"auvswarm {' '.join(words)} --help exits {proc.returncode}: "
                f"{(proc.stderr or proc.stdout).strip()[-300:]}"), ""
    return None, proc.stdout


def _parses(argv: list[str]) -> str | None:
    from auvswarm.sim.cli.main import build_parser
    try:
        build_parser().parse_args(argv[1:])
    except (Exception, SystemExit) as exc:   # the parser's UsageError, or argparse's exit
        return f"{shlex.join(argv)}: the parser refuses it: {exc!r}"
    return None


def check_block_command(argv: list[str], cwd: Path) -> str | None:
    """One command of a fenced block, as the module docstring says."""
    if _SHELL & set(argv) or argv[0] not in ("make", "auvswarm"):
        return f"{shlex.join(argv)}: not a make or auvswarm command this test can check"
    if argv[0] == "make":
        return check_make(argv)
    words = subcommand(argv)
    if words and words[0] in LONG:
        problem, _ = _help(words[:1])
        return problem or _parses(argv)
    proc = subprocess.run([str(AUVSWARM), *argv[1:]], cwd=cwd, capture_output=True,
                          text=True, timeout=600)
    if proc.returncode != 0:
        return (f"{shlex.join(argv)} exits {proc.returncode}: "
                f"{(proc.stderr or proc.stdout).strip()[-300:]}")
    return None


def check_table_command(command: str) -> str | None:
    """One command of a table, as the module docstring says."""
    argv = command.split()
    if argv[0] == "make":
        return check_make(argv)
    words = subcommand(argv)
    if not words:
        return f"{command}: no subcommand"
    problem, text = _help(words)
    if problem:
        return problem
    missing = [o for o in _OPTION.findall(command) if o not in text]
    return f"{command}: --help names no {', '.join(missing)}" if missing else None


def link_problems(text: str) -> list[str]:
    """Relative links that name no file of the repository."""
    targets = [t.split("#")[0] for t in _LINK.findall(text)
               if not re.match(r"[a-z]+:", t) and not t.startswith("#")]
    return [t for t in targets if not (ROOT / t).exists()]


# --- the README ----------------------------------------------------------------------

TEXT = README.read_text()
BLOCKS = block_commands(TEXT)
TABLE = table_commands(TEXT)


def test_readme_is_short():
    assert length_problem(TEXT) is None, length_problem(TEXT)


def test_readme_shows_its_commands():
    """The extraction finds what the README is for: the two commands, the subcommands."""
    shown = [shlex.join(c) for block in BLOCKS for c in block]
    assert {"make setup", "make run", "make test"} <= set(shown)
    assert any(c.startswith("auvswarm run ") for c in shown)
    subcommands = {" ".join(subcommand(c.split())) for c in TABLE if c.startswith("auvswarm")}
    assert {"run", "compare", "view", "sweep", "verify", "codegen", "bench"} <= subcommands


@pytest.mark.parametrize("index", range(len(BLOCKS)), ids=lambda i: f"block{i + 1}")
def test_block_commands_work(index, tmp_path):
    problems = []
    for argv in BLOCKS[index]:
        problem = check_block_command(argv, tmp_path)
        if problem:
            problems.append(problem)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("command", sorted(set(TABLE)))
def test_table_command_exists(command):
    problem = check_table_command(command)
    assert problem is None, problem


def test_links_name_files():
    assert not link_problems(TEXT), link_problems(TEXT)


# --- the checks, checked ---------------------------------------------------------------

BAD = """\
```sh
make no-such-target
auvswarm run paper-dy2 --no-such-option
auvswarm sweep paper-dy2 --runs many
python -c 'print(1)'
auvswarm scenarios | head -1
```

| command | what |
|---|---|
| `auvswarm run SCENARIO [--no-such-flag]` | an option run does not have |
| `auvswarm no-such-command X` | a subcommand that does not exist |

[a page](docs/no-such-page.md)
"""

GOOD = """\
```bash
make test   # a comment
auvswarm scenarios && auvswarm sweep paper-dy2 --runs 3
```

| `auvswarm run SCENARIO [--t-final T] [--out DIR]` | `make run` |
"""


def test_extractor_reads_lines_tables_and_chains():
    assert block_commands(GOOD) == [[["make", "test"], ["auvswarm", "scenarios"],
                                     ["auvswarm", "sweep", "paper-dy2", "--runs", "3"]]]
    assert table_commands(GOOD) == ["auvswarm run SCENARIO [--t-final T] [--out DIR]",
                                    "make run"]
    assert subcommand("auvswarm report robustness [SCENARIO] --runs N".split()) == [
        "report", "robustness"]


def test_checks_find_bad_lines(tmp_path):
    """Every bad line is reported, and the good ones are not."""
    (bad,) = block_commands(BAD)
    assert len(bad) == 5
    assert all(check_block_command(argv, tmp_path) for argv in bad), [
        shlex.join(argv) for argv in bad if not check_block_command(argv, tmp_path)]
    assert all(check_table_command(c) for c in table_commands(BAD))
    assert link_problems(BAD) == ["docs/no-such-page.md"]
    assert length_problem("line\n" * MAX_LINES) is None
    assert length_problem("line\n" * (MAX_LINES + 1))
    (good,) = block_commands(GOOD)
    assert [check_block_command(argv, tmp_path) for argv in good] == [None] * 3
    assert [check_table_command(c) for c in table_commands(GOOD)] == [None, None]
