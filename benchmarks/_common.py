"""Helpers shared by the benchmark scripts: machine and version info, statistics, JSON output."""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import statistics
import sys
from collections.abc import Sequence
from importlib import metadata
from typing import Any


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _version(dist: str, module: str | None = None) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        pass
    if module is not None:
        try:
            mod = __import__(module)
            return str(getattr(mod, "__version__", "unknown"))
        except ImportError:
            return None
    return None


def machine_info() -> dict[str, Any]:
    """Platform, CPU and load of this machine (the load says how noisy a run may be)."""
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "loadavg_1_5_15min": load,
    }


def versions() -> dict[str, str | None]:
    """Versions of the packages the benchmarks exercise (None: not installed)."""
    return {
        "uavland": _version("uavland", "uavland"),
        "pin": _version("pin", "pinocchio"),
        "numba": _version("numba", "numba"),
        "numpy": _version("numpy", "numpy"),
        "mujoco": _version("mujoco", "mujoco"),
    }


def now_iso() -> str:
    """Local date and time, to the second."""
    return _dt.datetime.now().astimezone().isoformat(timespec="seconds")


def summary(values: Sequence[float]) -> dict[str, Any]:
    """Median, minimum and maximum of repeated measurements, and all of them."""
    vals = [float(v) for v in values]
    return {
        "median": statistics.median(vals),
        "min": min(vals),
        "max": max(vals),
        "all": vals,
    }


def header_lines(machine: dict[str, Any], vers: dict[str, str | None]) -> list[str]:
    """Two lines describing the machine and the versions, for the printed tables."""
    v = ", ".join(f"{k} {val or 'absent'}" for k, val in vers.items())
    return [
        f"machine: {machine['platform']}, {machine['cpu_model']}, {machine['cpu_count']} CPUs, "
        f"Python {machine['python']}, load {machine['loadavg_1_5_15min']}",
        f"versions: {v}",
    ]


def print_json(obj: dict[str, Any]) -> None:
    """Print one JSON object on one line (the last line of a benchmark's output)."""
    print(json.dumps(obj, sort_keys=False, default=float), flush=True)
