"""numba's cache kept consistent across uavland's compiled modules (uavland._jitcache)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

import uavland
from uavland import _jitcache

PACKAGE = Path(uavland.__file__).parent


def _touch(directory: Path, *names: str) -> None:
    for name in names:
        (directory / name).write_bytes(b"x")


def test_a_changed_digest_drops_the_modules_cache_files_only(tmp_path: Path) -> None:
    _touch(
        tmp_path,
        "kernel.step_kernel-900.py311.nbi",
        "kernel.step_kernel-900.py311.1.nbc",
        "aba.advance-255.py311.nbi",
        "other.f-1.py311.nbi",  # another package's module: kept
        "kernel.notes.txt",  # not a cache file: kept
    )
    stems = ["kernel", "aba"]
    assert _jitcache.refresh_directory(tmp_path, "digest-1", stems) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [_jitcache.MARKER, "kernel.notes.txt", "other.f-1.py311.nbi"]
    )
    _touch(tmp_path, "kernel.step_kernel-900.py311.nbi")
    assert _jitcache.refresh_directory(tmp_path, "digest-1", stems) == 0  # same sources
    assert (tmp_path / "kernel.step_kernel-900.py311.nbi").exists()
    assert _jitcache.refresh_directory(tmp_path, "digest-2", stems) == 1  # a source changed
    assert (tmp_path / _jitcache.MARKER).read_text().strip() == "digest-2"


def test_an_unwritable_directory_is_left_alone(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere"
    assert _jitcache.refresh_directory(missing, "d", ["kernel"]) == 0
    assert not missing.exists()


def test_the_digest_follows_every_source_byte(tmp_path: Path) -> None:
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    first = _jitcache.sources_digest([a, b], "numba 1")
    b.write_text("y = 3\n")
    assert _jitcache.sources_digest([a, b], "numba 1") != first
    assert _jitcache.sources_digest([a, b], "numba 2") != _jitcache.sources_digest(
        [a, b], "numba 1"
    )


def test_every_module_with_compiled_functions_is_listed() -> None:
    compiled = {
        "uavland." + ".".join(p.relative_to(PACKAGE).with_suffix("").parts)
        for p in PACKAGE.rglob("*.py")
        if "njit" in p.read_text()
    }
    assert compiled == set(_jitcache.COMPILED_MODULES)


def test_the_import_leaves_a_current_marker_beside_the_caches() -> None:
    import numba

    modules = [importlib.import_module(name) for name in _jitcache.COMPILED_MODULES]
    layout = [importlib.import_module(name) for name in _jitcache.LAYOUT_MODULES]
    files = [Path(str(m.__file__)) for m in modules + layout]
    digest = _jitcache.sources_digest(files, extra=f"numba {numba.__version__}")
    for module in modules:
        for value in vars(module).values():
            path = getattr(getattr(value, "_cache", None), "_cache_path", None)
            if path and Path(path).is_dir() and sys.modules.get(module.__name__):
                marker = Path(path) / _jitcache.MARKER
                assert marker.read_text().strip() == digest


class _FakeDispatcher:
    """What is_cold reads of a numba dispatcher: its cache's index file."""

    def __init__(self, index: Path) -> None:
        cache_file = type("CacheFile", (), {"_index_path": str(index)})()
        self._cache = type("Cache", (), {"_cache_file": cache_file})()


def _fake_engine(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, *, cached: bool) -> None:
    index = tmp_path / "engine.step-1.py311.nbi"
    if cached:
        index.write_bytes(b"x")
    module = type(sys)("uavland_fake_engine")
    module.step = _FakeDispatcher(index)  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "uavland_fake_engine", module)
    monkeypatch.setattr(_jitcache, "ENGINE_ENTRY_POINTS", (("uavland_fake_engine", "step"),))
    monkeypatch.setattr(_jitcache, "_announced", False)


def test_a_cold_cache_is_announced_once_on_stderr(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _fake_engine(monkeypatch, tmp_path, cached=False)
    assert _jitcache.is_cold()
    _jitcache.announce_if_cold()
    _jitcache.announce_if_cold()
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("compiling the engine, once, about 20 s") == 1


def test_a_warm_cache_is_not_announced(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _fake_engine(monkeypatch, tmp_path, cached=True)
    assert not _jitcache.is_cold()
    _jitcache.announce_if_cold()
    assert capsys.readouterr() == ("", "")


def test_the_real_engine_entry_points_have_caches_to_check() -> None:
    # is_cold reads numba's own cache objects: a numba upgrade that renames them must fail here,
    # not silently make every run "cold" (or none).
    for module_name, function in _jitcache.ENGINE_ENTRY_POINTS:
        dispatcher = getattr(importlib.import_module(module_name), function)
        assert Path(dispatcher._cache._cache_file._index_path).suffix == ".nbi"
