"""The code stays ruff-clean under the rule set configured in pyproject.toml ([tool.ruff])."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _ruff() -> list[str] | None:
    exe = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    return [exe] if exe else None


def test_ruff_finds_nothing():
    ruff = _ruff()
    if ruff is None:
        pytest.skip("ruff is not installed (it is in the [test] extra: pip install -e '.[test]')")
    proc = subprocess.run([*ruff, "check", "--no-cache", "--output-format", "concise", "src", "tests", "benchmarks",
                           "analysis"], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_ruff_would_find_a_fault(tmp_path):
    """The check can fail: the configured rules flag an unused import and an undefined name."""
    ruff = _ruff()
    if ruff is None:
        pytest.skip("ruff is not installed")
    bad = tmp_path / "bad.py"
    bad.write_text("import os\n\nprint(undefined_name)\n")
    proc = subprocess.run([*ruff, "check", "--no-cache", "--config", str(REPO / "pyproject.toml"), "--output-format",
                           "concise", str(bad)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "F401" in proc.stdout and "F821" in proc.stdout
