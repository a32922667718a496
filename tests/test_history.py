"""Code says what it does and why, not how it came to be: no work-tracker numbers or
session words in the code, the tests, the Makefile, the C examples or the scenario files
(git keeps the history; measured figures live in the benchmarks' output and docs/)."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Where the code lives: every tracked file below these (generated/ is the generator's).
PLACES = ("model", "sim", "codegen", "tests", "c_example", "Makefile", ".ci")
#: Tracker numbers and session words, spelled with \s so that this file does not match.
HISTORY = re.compile(r"\bissues?\s#?\d+|\bthis\sstop\b|\bthe\sstop\sbefore\b|\bnext\sstop\b"
                     r"|\bthe\sissue'?s?\b", re.I)


def _tracked() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "--", *PLACES], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.split()
    return [ROOT / name for name in out]


def test_no_history_in_the_code():
    files = _tracked()
    assert any(p.suffix == ".yaml" for p in files) and any(p.suffix == ".py" for p in files)
    found = {}
    for path in files:
        text = path.read_text(errors="replace")
        hits = [m.group(0) for m in HISTORY.finditer(text)]
        if hits:
            found[str(path.relative_to(ROOT))] = hits
    assert found == {}


def test_the_pattern_finds_history():
    for line in ("(issue\t13; model/startup.py)", "Issues\t#10 and 12", "measured this\tstop",
                 "the\tstop before", "#: The\tissue's flags", "as the\tissue asks"):
        assert HISTORY.search(line), line
    assert not HISTORY.search("a follower that issues a message; the safety filter stops it")
