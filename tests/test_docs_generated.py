"""The numbers of docs/reproduction.md are generated from docs/results (docs/results/render.py)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]


def test_reproduction_tables_are_up_to_date_with_the_committed_results():
    result = subprocess.run([sys.executable, str(ROOT / "docs" / "results" / "render.py"), "--check"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "missing" not in result.stderr, result.stderr
