"""``import uavland`` stays light: the sweep machinery is imported on first use."""

from __future__ import annotations

import subprocess
import sys

import uavland


def test_import_uavland_does_not_import_the_sweep() -> None:
    code = "import sys, uavland; print('uavland.sweep' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_sweep_names_are_served_on_first_use() -> None:
    from uavland import sweep

    for name in uavland._SWEEP_NAMES:
        assert getattr(uavland, name) is getattr(sweep, name)
        assert name in dir(uavland) and name in uavland.__all__


def test_an_unknown_name_is_an_attribute_error() -> None:
    try:
        uavland.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:  # pragma: no cover - the point of the test
        raise AssertionError("uavland.no_such_name resolved")


def test_import_uavland_cli_does_not_import_the_sweep_nor_the_figures() -> None:
    code = (
        "import sys, uavland.cli; "
        "print(sorted(m for m in sys.modules if m == 'matplotlib' or "
        "m.startswith(('uavland.sweep', 'uavland.viz', 'matplotlib.'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_building_the_parser_imports_no_sweep_either() -> None:
    code = (
        "import sys, uavland.cli; uavland.cli.build_parser(); "
        "print(sorted(m for m in sys.modules if m.startswith(('uavland.sweep', 'uavland.viz'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
