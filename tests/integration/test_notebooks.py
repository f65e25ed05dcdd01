"""The example notebooks (examples/*.ipynb) run from top to bottom in a kernel of this Python,
and show what they say they show: figures, data frames, the replay inline, the files written.

The repository keeps them without outputs; each is executed here in a fresh temporary folder.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")
from jupyter_client.kernelspec import KernelSpec, KernelSpecManager  # noqa: E402
from jupyter_client.manager import AsyncKernelManager  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))
#: Longest a cell may take [s]: the longest cell (the coarse boundary map) takes about 5 s on
#: the project's two cores; the margin covers a loaded CI machine and a cold numba cache.
CELL_TIMEOUT_S = 180
#: Longest a whole notebook may take [s]: each runs in well under 30 s on two cores (kernel
#: start-up and imports included); this bound catches a notebook that grew into a real study.
NOTEBOOK_BUDGET_S = 90

#: What each notebook must show: outputs of each MIME type (at least), text its cells print,
#: files it writes into its working folder (with their first bytes).
EXPECTED: dict[str, dict[str, Any]] = {
    "drop_study.ipynb": {
        # Figure 7 and one drop's four legs
        "image/png": 2,
        # the summary, the describe() table, and the replay
        "text/html": 3,
        "html": ["<table", "<iframe srcdoc="],
        "files": {"figure7.pdf": b"%PDF"},
        "text": ["samples,"],
    },
    "boundary_study.ipynb": {
        # Figure 10 and the landing beyond the boundary
        "image/png": 2,
        # the table by slope and by transition
        "text/html": 2,
        "html": ["<table", "vy_max_mps", "vy_below_mps"],
        "files": {},
        "text": ["landings in", "overturned: True", "safe True", "safe False"],
    },
}


class ThisPython(KernelSpecManager):  # type: ignore[misc]
    """Every kernel name means ipykernel in the interpreter running the tests, whatever kernel
    specs are installed (a ``python3`` spec elsewhere may point at another Python)."""

    def get_kernel_spec(self, kernel_name: str) -> KernelSpec:
        return KernelSpec(
            argv=[sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
            display_name=f"Python ({sys.executable})",
            language="python",
        )


def execute(path: Path, cwd: Path) -> tuple[Any, float]:
    """The executed notebook (outputs filled in) and its wall time [s]."""
    nb = nbformat.read(path, as_version=4)
    km = AsyncKernelManager(kernel_name="python3", kernel_spec_manager=ThisPython())
    client = nbclient.NotebookClient(
        nb, km=km, timeout=CELL_TIMEOUT_S, resources={"metadata": {"path": str(cwd)}}
    )
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError, with the traceback, if a cell fails
    return nb, time.perf_counter() - start


def outputs(nb: Any) -> list[Any]:
    return [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs]


def test_there_are_notebooks_and_each_has_its_expectations() -> None:
    assert len(NOTEBOOKS) >= 2
    assert sorted(p.name for p in NOTEBOOKS) == sorted(EXPECTED)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_the_repository_keeps_the_notebook_without_outputs(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["language"] == "python"
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [], f"stored outputs in {path.name}: strip them"
            assert cell.execution_count is None, f"stored execution count in {path.name}"


@pytest.mark.slow
@pytest.mark.timeout(2 * NOTEBOOK_BUDGET_S)
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_the_notebook_runs_and_shows_what_it_says(path: Path, tmp_path: Path) -> None:
    expected = EXPECTED[path.name]
    nb, took = execute(path, tmp_path)
    assert took < NOTEBOOK_BUDGET_S, f"{path.name} took {took:.1f} s"
    outs = outputs(nb)
    assert not [o for o in outs if o.output_type == "error"]
    assert all(cell.execution_count is not None for cell in nb.cells if cell.cell_type == "code")
    shown = Counter(mime for o in outs for mime in o.get("data", {}))
    for mime in ("image/png", "text/html"):
        assert shown[mime] >= expected[mime], f"{path.name}: {dict(shown)}"
    html = "\n".join(o.data["text/html"] for o in outs if "text/html" in o.get("data", {}))
    for piece in expected["html"]:
        assert piece in html, f"{path.name} shows no {piece!r}"
    text = "\n".join(o.text for o in outs if o.output_type == "stream")
    for piece in expected["text"]:
        assert piece in text, f"{path.name} prints no {piece!r}:\n{text}"
    # a figure shows as a picture, never as its repr alone
    assert "<Figure size" not in "\n".join(
        o.get("data", {}).get("text/plain", "")
        for o in outs
        if "image/png" not in o.get("data", {})
    )
    for name, head in expected["files"].items():
        assert (tmp_path / name).read_bytes().startswith(head), name
