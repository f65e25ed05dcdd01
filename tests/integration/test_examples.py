"""Every script in examples/ runs to completion (each takes a few seconds)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.py"))
#: A few seconds each on the project's machine; the margin covers a cold numba cache.
TIMEOUT_S = 300


def test_there_are_examples() -> None:
    assert EXAMPLES


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=TIMEOUT_S
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip()  # it reports something


UNGUARDED = """
import uavland.sensitivity as s
s.boundary_sensitivity({"friction.mu_s": [1.0]}, vy_max=0.5, scan=0.25, workers=2)
"""


def test_an_unguarded_script_gets_told_what_to_do(tmp_path: Path) -> None:
    """Parallel work at a script's top level: the workers re-import the script and die; the
    message names the cure instead of multiprocessing's BrokenProcessPool."""
    script = tmp_path / "unguarded.py"
    script.write_text(UNGUARDED)
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=TIMEOUT_S
    )
    assert done.returncode != 0
    # The error is the traceback's last line of uavland's; multiprocessing's resource tracker
    # may add a warning about the dead pool's semaphore after it (seen in a fresh clone).
    lines = done.stderr.strip().splitlines()
    (error,) = [line for line in lines if line.startswith("uavland.errors.")][-1:]
    assert 'if __name__ == "__main__":' in error
