"""``python -m uavland.cli``: the ``uavland`` command."""

from uavland.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
