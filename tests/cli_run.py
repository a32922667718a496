"""Running ``auvswarm run`` on a scenario file in a subprocess, for the one-line error
contract (imported by the tests: pytest puts tests/ on the path)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

CLI = "import sys; from auvswarm.sim.cli.main import main; sys.exit(main())"


def run_error(tmp_path: Path, document: str) -> str:
    """``auvswarm run`` on ``document`` (YAML text): asserts exit status 2 and a one-line
    standard error, and returns that line."""
    f = tmp_path / "bad.yaml"
    f.write_text(document)
    r = subprocess.run([sys.executable, "-c", CLI, "run", str(f), "--no-figures",
                        "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]
