"""docs/tutorial.rst runs as written: its Python blocks, in order, in one session, each printing
exactly the text block that follows it (simulations are deterministic)."""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import pytest

TUTORIAL = Path(__file__).resolve().parents[2] / "docs" / "tutorial.rst"
INDENT = "   "


def blocks(text: str) -> list[tuple[str, str | None]]:
    """(python code, expected output or None) for each python code block, in order."""
    lines = text.splitlines()
    found: list[tuple[str, str]] = []  # (language, body)
    i = 0
    while i < len(lines):
        match = re.match(r"^\.\. code-block:: (\w+)\s*$", lines[i])
        if not match:
            i += 1
            continue
        i += 1
        body: list[str] = []
        while i < len(lines) and (not lines[i].strip() or lines[i].startswith(INDENT)):
            body.append(lines[i][len(INDENT) :])
            i += 1
        found.append((match.group(1), "\n".join(body).strip("\n")))
    out: list[tuple[str, str | None]] = []
    for k, (language, body) in enumerate(found):
        if language != "python":
            continue
        following = found[k + 1] if k + 1 < len(found) else None
        expected = following[1] if following and following[0] == "text" else None
        out.append((body, expected))
    return out


def test_the_tutorial_runs_and_prints_what_it_shows(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    parts = blocks(TUTORIAL.read_text())
    assert len(parts) >= 8
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "tutorial"}
    for code, expected in parts:
        captured = io.StringIO()
        with contextlib.redirect_stdout(captured):
            exec(compile(code, str(TUTORIAL), "exec"), namespace)  # noqa: S102
        if expected is not None:
            got = [line.rstrip() for line in captured.getvalue().rstrip("\n").splitlines()]
            assert got == expected.splitlines(), f"block:\n{code}"
    for name in ("drop_slope.png", "drop_slope.npz", "drop_slope.html", "boundary.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert os.listdir(tmp_path)
