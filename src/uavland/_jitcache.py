"""Keep numba's on-disk cache of uavland's compiled functions consistent across files.

numba (``cache=True``) checks a cached function against its *own* source file only. A
compiled function that calls compiled functions of *other* files (``aba.advance`` calls
``kernel.stage_contacts``, which calls ``contact_step.footpads_step`` and the laws) keeps
its cached copy of them after they change: stale physics, silently (seen here: an edit of
the kernel's servo law did not reach ``aba.advance``). This module treats the compiled modules
as one unit: a digest of their sources (and numba's version) is stored beside each cache
directory, and when it differs, every cached entry of those modules there is deleted before
anything is compiled or loaded. A reinstalled package rewrites every file, so the digest
matters mostly for edits of a development checkout, but it makes either case safe.
"""

from __future__ import annotations

import hashlib
import logging
from collections.abc import Iterable, Sequence
from pathlib import Path
from types import ModuleType

log = logging.getLogger("uavland")

#: The modules holding numba-compiled functions (all imported by ``uavland/__init__``).
COMPILED_MODULES = (
    "uavland.absorber",
    "uavland.actuators",
    "uavland.contact",
    "uavland.contact_step",
    "uavland.kernel",
    "uavland.aba",
    "uavland.stability",
)
#: Modules whose sources the compiled functions read at compile time without compiling
#: anything themselves (the layout's constants are frozen into the machine code).
LAYOUT_MODULES = ("uavland.layout",)
#: Marker file written in each cache directory.
MARKER = "uavland-jit-sources.sha256"
#: Suffixes of numba's cache files (index and data).
CACHE_SUFFIXES = (".nbi", ".nbc")


def sources_digest(files: Iterable[Path], extra: str = "") -> str:
    """SHA-256 of the files' bytes (in the given order) and an extra string."""
    h = hashlib.sha256(extra.encode())
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def refresh_directory(directory: Path, digest: str, module_stems: Sequence[str]) -> int:
    """Delete the modules' cache files in a directory unless its marker holds ``digest``.

    Returns the number of files deleted. A directory that cannot be read or written is left
    alone (numba then caches elsewhere or not at all).
    """
    marker = directory / MARKER
    try:
        if marker.is_file() and marker.read_text().strip() == digest:
            return 0
        removed = 0
        if directory.is_dir():
            prefixes = tuple(f"{stem}." for stem in module_stems)
            for entry in directory.iterdir():
                if entry.suffix in CACHE_SUFFIXES and entry.name.startswith(prefixes):
                    entry.unlink(missing_ok=True)
                    removed += 1
            marker.write_text(digest + "\n")
        return removed
    except OSError as exc:  # read-only install, a race with another process: harmless
        log.debug("numba cache directory %s not refreshed: %s", directory, exc)
        return 0


def refresh(modules: Sequence[ModuleType]) -> int:
    """Refresh the cache directories of the compiled functions of ``modules`` (see above)."""
    import numba

    files = [Path(str(m.__file__)) for m in modules]
    digest = sources_digest(files, extra=f"numba {numba.__version__}")
    stems = [f.stem for f in files]
    directories: set[Path] = set()
    for module in modules:
        for value in vars(module).values():
            cache = getattr(value, "_cache", None)
            path = getattr(cache, "_cache_path", None)
            if path:
                directories.add(Path(path))
    return sum(refresh_directory(d, digest, stems) for d in sorted(directories))


#: The compiled entry points whose cache files tell whether the engine is compiled already:
#: (module, function) of the step loop and its kernel (everything else compiles with them).
ENGINE_ENTRY_POINTS = (("uavland.aba", "advance"), ("uavland.aba", "compute"))
#: What the first compile costs on this project's 2-core reference machine (measured with
#: ``uavland warmup`` on an empty cache, see docs/installation.rst) [s].
COLD_COMPILE_S = 20.0
_announced = False


def is_cold() -> bool:
    """Whether numba has no cached copy of the engine's entry points (the next run compiles)."""
    import importlib

    for module_name, function in ENGINE_ENTRY_POINTS:
        dispatcher = getattr(importlib.import_module(module_name), function)
        cache = getattr(dispatcher, "_cache", None)
        index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
        if index is None or not Path(index).is_file():
            return True
    return False


def announce_if_cold() -> None:
    """Say once per process, on stderr, that the engine is being compiled when its cache is cold.

    A new user's first simulation otherwise looks like a hang of about 20 s.
    """
    global _announced
    if _announced:
        return
    _announced = True
    if is_cold():
        import sys

        print(
            f"uavland: compiling the engine, once, about {COLD_COMPILE_S:.0f} s "
            "(numba; later runs load it from the cache; `uavland warmup` does it ahead of time)",
            file=sys.stderr,
            flush=True,
        )
