"""The package as a user receives it: the wheel and the sdist build, their metadata pass
``twine check``, the wheel carries its data and imports from its own files, and the
citation file and the changelog agree with the version."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

import uavland

ROOT = Path(__file__).resolve().parents[2]
#: Building both distributions with build isolation takes about 5 s here (pip's cache warm).
BUILD_TIMEOUT_S = 600


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("build")
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [sys.executable, "-m", "build", "--wheel", "--sdist", "--outdir", str(out), str(ROOT)],
        check=True,
        capture_output=True,
        timeout=BUILD_TIMEOUT_S,
    )
    return out


def _wheel(dist: Path) -> Path:
    (wheel,) = dist.glob("uavland-*.whl")
    return wheel


def test_twine_check_passes(dist: Path) -> None:
    twine = shutil.which("twine", path=str(Path(sys.executable).parent))
    if twine is None:
        pytest.skip("twine is not installed (the dev extra has it)")
    files = sorted(str(p) for p in dist.iterdir())
    result = subprocess.run(
        [twine, "check", "--strict", *files], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_wheel_metadata_names_urls_pythons_and_no_yourdfpy(dist: Path) -> None:
    with zipfile.ZipFile(_wheel(dist)) as archive:
        name = next(n for n in archive.namelist() if n.endswith(".dist-info/METADATA"))
        meta = Parser().parsestr(archive.read(name).decode())
    assert meta["Version"] == uavland.__version__
    urls = {entry.split(",")[0] for entry in meta.get_all("Project-URL")}
    assert {"Homepage", "Documentation", "Source", "Issues", "Changelog"} <= urls
    classifiers = set(meta.get_all("Classifier"))
    for minor in (10, 11, 12):
        assert f"Programming Language :: Python :: 3.{minor}" in classifiers
    assert meta["Requires-Python"] == ">=3.10"
    core = [r for r in meta.get_all("Requires-Dist") if "extra ==" not in r]
    assert not any(r.startswith("yourdfpy") for r in core), core


def test_wheel_carries_the_papers_figures_and_imports_from_its_own_files(
    dist: Path, tmp_path: Path
) -> None:
    with zipfile.ZipFile(_wheel(dist)) as archive:
        names = set(archive.namelist())
        archive.extractall(tmp_path / "site")
    assert {"uavland/data/paper_targets.toml", "uavland/py.typed"} <= names
    code = (
        "import uavland, uavland.paper as p; print(uavland.__file__); "
        "print(p.target('drop_test.step_0_05m.leg1_peak_normal_force_simulink_n'))"
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    result = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    where, value = result.stdout.split()
    assert Path(where).is_relative_to(tmp_path / "site")
    assert float(value) == 2644.0


def test_citation_file_cites_the_software_and_the_paper() -> None:
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software"
    assert cff["version"] == uavland.__version__
    assert cff["authors"]
    (paper,) = cff["references"]
    assert paper["type"] == "article"
    assert "Landing Stability of Four-Legged Adaptive Landing Gear" in paper["title"]


def test_changelog_follows_keep_a_changelog_and_knows_this_version() -> None:
    text = (ROOT / "CHANGELOG.md").read_text()
    assert "keepachangelog.com" in text
    assert "## [Unreleased]" in text
    assert f"## [{uavland.__version__}]" in text
