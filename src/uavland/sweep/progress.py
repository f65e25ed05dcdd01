"""Progress of a sweep: a tqdm bar on a terminal, silence in CI and with ``quiet``.

The bar counts the simulations run in this sweep (its rate and ETA are theirs); results taken
from the store are shown beside it, as are failures. A boundary search learns its total as it
goes (each bisection round adds tasks), so the total grows. Everything else a sweep has to say
goes to the ``uavland.sweep`` logger.
"""

from __future__ import annotations

import os
import sys
from collections import Counter
from typing import Any, TextIO


def _interactive(stream: TextIO) -> bool:
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        return False
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class Progress:
    """Counts of a sweep, and the bar that shows them.

    Args:
        enabled: Show a bar: True, False, or None (only on an interactive terminal outside
            CI).
        description: Text in front of the bar.
        stream: Where the bar goes (stderr).
    """

    def __init__(
        self,
        enabled: bool | None = None,
        description: str = "simulations",
        stream: TextIO | None = None,
    ) -> None:
        self.stream = stream or sys.stderr
        self.enabled = _interactive(self.stream) if enabled is None else bool(enabled)
        self.description = description
        self.ran: Counter[str] = Counter()
        self.reused: Counter[str] = Counter()
        self.total = 0
        self._bar: Any = None

    def _ensure(self) -> Any:
        if self._bar is None and self.enabled:
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.total,
                desc=self.description,
                unit="sim",
                file=self.stream,
                dynamic_ncols=True,
                smoothing=0.05,
                leave=True,
            )
        return self._bar

    def expect(self, n: int) -> None:
        """``n`` more simulations will run."""
        self.total += n
        bar = self._ensure()
        if bar is not None:
            bar.total = self.total
            bar.refresh()

    def done(self, outcome: str, reused: bool = False) -> None:
        """One result arrived (or was taken from the store)."""
        (self.reused if reused else self.ran)[outcome] += 1
        bar = self._ensure()
        if bar is None:
            return
        if not reused:
            bar.update(1)
        failed = sum(self.ran[o] for o in ("error", "timeout"))
        bar.set_postfix(
            reused=sum(self.reused.values()),
            stable=self.ran["stable"],
            failed=failed,
            refresh=False,
        )

    def close(self) -> None:
        """Close the bar (the counts stay)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


__all__ = ["Progress"]
