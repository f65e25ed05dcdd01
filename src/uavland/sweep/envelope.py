"""The landing envelope: is a touchdown at (slope, vy) safe, and by how much?

The paper's stated use of its Figure 10 is *landing judgment*. A :class:`LandingEnvelope`
holds, per mapped slope, the intervals of speeds simulated stable, built from a boundary table
or straight from a results store (any mix of boundary searches and grids of one family), and
answers:

* ``is_safe(slope_deg, vy)``: inside a stable interval at the mapped slopes on both sides of
  ``slope_deg`` (conservative between slopes: stable at both neighbours), within the mapped
  slopes, and not in the excluded region at the query's own slope;
* ``margin(slope_deg, vy)``: the signed distance to the boundary [m/s]: positive inside (the
  smaller of the distances at the two neighbouring slopes), negative outside (minus the
  distance to the nearest safe speed).

The intervals end at the outermost speeds *simulated stable*; between two simulated points of
different outcomes (one resolution step apart after a boundary search) the envelope says
unsafe. Negative slopes (the ground rising towards -y) are answered by the mirror symmetry of
the vehicle, (-alpha, vy) = (alpha, -vy), unless ``mirror=False``.

An envelope is one JSON file (:meth:`save`, :meth:`load`) and answers ``uavland envelope
query``.
"""

from __future__ import annotations

import bisect
import json
import math
import time
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uavland._version import __version__
from uavland.errors import ParameterError
from uavland.sweep.landing import exclusion_edge, is_excluded
from uavland.sweep.lattice import stable_runs
from uavland.sweep.store import ResultStore

if TYPE_CHECKING:
    from uavland.sweep.results import BoundaryResult

#: The file format's name and version.
FORMAT = "uavland.landing-envelope"
FORMAT_VERSION = 1


@dataclass(frozen=True, slots=True)
class EnvelopeQuery:
    """The answer to one query.

    Attributes:
        slope_deg: The query's slope [deg].
        vy_mps: Its speed [m/s].
        safe: Whether the landing is judged safe.
        margin_mps: Signed distance to the boundary [m/s] (positive inside; None when the
            slope is outside the mapped range).
        interval_mps: The safe interval containing vy at this slope (conservative between
            mapped slopes), or None.
        reason: Why, in words.
    """

    slope_deg: float
    vy_mps: float
    safe: bool
    margin_mps: float | None
    interval_mps: tuple[float, float] | None
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "slope_deg": self.slope_deg,
            "vy_mps": self.vy_mps,
            "safe": self.safe,
            "margin_mps": self.margin_mps,
            "interval_mps": None if self.interval_mps is None else list(self.interval_mps),
            "reason": self.reason,
        }


def _margin(intervals: Sequence[tuple[float, float]], vy: float) -> float:
    """Signed distance of vy to the union of intervals (+inside, -outside; -inf if none)."""
    best = -math.inf
    for lo, hi in intervals:
        if lo <= vy <= hi:
            return min(vy - lo, hi - vy)
        best = max(best, -(lo - vy if vy < lo else vy - hi))
    return best


def _containing(intervals: Sequence[tuple[float, float]], vy: float) -> tuple[float, float] | None:
    for lo, hi in intervals:
        if lo <= vy <= hi:
            return (lo, hi)
    return None


@dataclass(frozen=True, slots=True)
class LandingEnvelope:
    """Stable intervals of vy per mapped slope.

    Attributes:
        slopes_deg: Mapped slopes, increasing [deg].
        intervals: Per slope, the stable intervals [(lo, hi), ...] [m/s].
        vz_mps: The descent speed of the map [m/s] (for the excluded region).
        vy_range_mps: The speeds the map covers [m/s].
        mirror: Answer negative slopes by mirror symmetry.
        meta: Where it came from (gear, family, vehicle, physics, version, ...).
    """

    slopes_deg: tuple[float, ...]
    intervals: tuple[tuple[tuple[float, float], ...], ...]
    vz_mps: float = 1.5
    vy_range_mps: tuple[float, float] = (-15.0, 15.0)
    mirror: bool = True
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.slopes_deg:
            raise ParameterError("envelope", "has no mapped slope")
        if list(self.slopes_deg) != sorted(set(self.slopes_deg)):
            raise ParameterError("slopes_deg", "must increase strictly")
        if len(self.intervals) != len(self.slopes_deg):
            raise ParameterError("intervals", "needs one list of intervals per slope")

    # ---------------------------------------------------------------------- builders
    @classmethod
    def from_boundary(cls, result: BoundaryResult, mirror: bool = True) -> LandingEnvelope:
        """From a boundary table: the stable runs of the points it evaluated."""
        s = result.settings
        return cls(
            slopes_deg=tuple(b.slope_deg for b in result.boundaries),
            intervals=tuple(tuple(b.stable_intervals()) for b in result.boundaries),
            vz_mps=float(s.get("vz_mps", 1.5)),
            vy_range_mps=tuple(s.get("vy_range_mps", (-15.0, 15.0))),
            mirror=mirror,
            meta=_meta(s, result.family, "boundary search"),
        )

    @classmethod
    def from_store(
        cls,
        store: ResultStore | str | Path,
        family: str | None = None,
        *,
        mirror: bool = True,
    ) -> LandingEnvelope:
        """From the rows of one family in a results store.

        Args:
            store: A store or its path.
            family: The family key, or a unique prefix of it; may be omitted when the store
                holds a single family.
            mirror: Answer negative slopes by mirror symmetry.
        """
        own = not isinstance(store, ResultStore)
        db = store if isinstance(store, ResultStore) else ResultStore(store)
        try:
            fam = _pick_family(db, family)
            points: dict[float, list[tuple[float, str]]] = defaultdict(list)
            inputs: dict[str, Any] = {}
            for row in db.rows(fam):
                points[row.slope_deg].append((row.vy_mps, row.result.outcome))
                inputs = row.inputs
        finally:
            if own:
                db.close()
        slopes = sorted(points)
        vz = float(inputs.get("vz_mps", 1.5))
        intervals = []
        lo = min(v for pts in points.values() for v, _ in pts)
        hi = max(v for pts in points.values() for v, _ in pts)
        for s in slopes:
            pts = sorted(points[s])
            intervals.append(tuple(stable_runs(pts)))
        shared = {k: v for k, v in inputs.items() if k not in ("slope_deg", "vy_mps")}
        return cls(
            slopes_deg=tuple(slopes),
            intervals=tuple(intervals),
            vz_mps=vz,
            vy_range_mps=(lo, hi),
            mirror=mirror,
            meta=_meta(shared, fam, f"results store {getattr(db, 'path', '')}"),
        )

    # ------------------------------------------------------------------------ queries
    def query(self, slope_deg: float, vy: float) -> EnvelopeQuery:
        """Judge a touchdown at (slope_deg, vy).

        Args:
            slope_deg: Slope [deg]; negative rises towards -y (answered by mirror symmetry).
            vy: Horizontal speed along +y [m/s].
        """
        for name, value in (("slope_deg", slope_deg), ("vy", vy)):
            if isinstance(value, bool) or not math.isfinite(float(value)):
                raise ParameterError(name, f"must be a finite number, got {value!r}")
        slope, v = float(slope_deg), float(vy)
        if slope < 0.0:
            if not self.mirror:
                return EnvelopeQuery(
                    slope_deg, vy, False, None, None, "negative slope and mirror=False"
                )
            slope, v = -slope, -v
        lo_s, hi_s = self.slopes_deg[0], self.slopes_deg[-1]
        if not lo_s - 1e-9 <= slope <= hi_s + 1e-9:
            return EnvelopeQuery(
                slope_deg,
                vy,
                False,
                None,
                None,
                f"slope {abs(slope):g} deg is outside the mapped slopes [{lo_s:g}, {hi_s:g}] deg",
            )
        k = bisect.bisect_left(self.slopes_deg, slope - 1e-9)
        if math.isclose(self.slopes_deg[k], slope, abs_tol=1e-9):
            neighbours = [k]
        else:
            neighbours = [k - 1, k]
        margins = [_margin(self.intervals[i], v) for i in neighbours]
        margin = min(margins)
        boxes = [_containing(self.intervals[i], v) for i in neighbours]
        interval = None
        if all(b is not None for b in boxes):
            interval = (
                max(b[0] for b in boxes if b is not None),
                min(b[1] for b in boxes if b is not None),
            )
        edge = exclusion_edge(slope, self.vz_mps)
        where = " and ".join(f"{self.slopes_deg[i]:g}" for i in neighbours) + " deg"
        if is_excluded(slope, v, self.vz_mps) and edge is not None:
            return EnvelopeQuery(
                slope_deg,
                vy,
                False,
                -(edge - v) if margin > 0 else margin,
                None,
                f"excluded: the ground falls away faster than the descent (|vy| tan alpha > "
                f"vz; edge {edge:+.3f} m/s)",
            )
        if edge is not None and interval is not None:
            interval = (max(interval[0], edge), interval[1])
            margin = min(margin, v - edge)
        safe = margin >= 0.0 and interval is not None
        if safe:
            lo_i, hi_i = interval  # type: ignore[misc]
            reason = f"inside the stable interval [{lo_i:+.3f}, {hi_i:+.3f}] m/s at {where}"
        elif math.isinf(margin):
            reason = f"no stable speed mapped at {where}"
        else:
            reason = f"outside the stable intervals at {where}, {-margin:.3f} m/s beyond"
        return EnvelopeQuery(
            slope_deg,
            vy,
            safe,
            None if math.isinf(margin) else round(float(margin), 10),
            interval if safe else None,
            reason,
        )

    def is_safe(self, slope_deg: float, vy: float) -> bool:
        """Whether a touchdown at (slope_deg [deg], vy [m/s]) is judged safe."""
        return self.query(slope_deg, vy).safe

    def margin(self, slope_deg: float, vy: float) -> float:
        """Signed distance to the boundary [m/s]: positive inside, negative outside.

        -inf when the slope is outside the mapped range or nothing is stable there.
        """
        m = self.query(slope_deg, vy).margin_mps
        return -math.inf if m is None else m

    # ---------------------------------------------------------------------------- I/O
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (the file's content)."""
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "slopes_deg": list(self.slopes_deg),
            "intervals_mps": [[list(iv) for iv in ivs] for ivs in self.intervals],
            "vz_mps": self.vz_mps,
            "vy_range_mps": list(self.vy_range_mps),
            "mirror": self.mirror,
            "meta": self.meta,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LandingEnvelope:
        """Rebuild from :meth:`to_dict`."""
        if data.get("format") != FORMAT:
            raise ParameterError("envelope", f"is not a {FORMAT} file")
        if int(data.get("format_version", 0)) > FORMAT_VERSION:
            raise ParameterError(
                "envelope",
                f"format version {data.get('format_version')} is newer than this uavland "
                f"reads ({FORMAT_VERSION})",
            )
        return cls(
            slopes_deg=tuple(float(s) for s in data["slopes_deg"]),
            intervals=tuple(
                tuple((float(a), float(b)) for a, b in ivs) for ivs in data["intervals_mps"]
            ),
            vz_mps=float(data["vz_mps"]),
            vy_range_mps=tuple(float(v) for v in data["vy_range_mps"]),  # type: ignore[arg-type]
            mirror=bool(data.get("mirror", True)),
            meta=dict(data.get("meta", {})),
        )

    def save(self, path: str | Path) -> Path:
        """Write the envelope as one JSON file."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=1) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> LandingEnvelope:
        """Read an envelope written by :meth:`save`."""
        try:
            data = json.loads(Path(path).read_text())
        except FileNotFoundError:
            raise ParameterError("envelope", f"no such file: {str(path)!r}") from None
        except json.JSONDecodeError as exc:
            raise ParameterError("envelope", f"{str(path)!r} is not JSON: {exc}") from None
        except UnicodeDecodeError:
            raise ParameterError(
                "envelope", f"{str(path)!r} is not an envelope (not text: a binary file?)"
            ) from None
        except OSError as exc:
            raise ParameterError("envelope", f"cannot read {str(path)!r}: {exc.strerror}") from None
        try:
            return cls.from_dict(data)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            if isinstance(exc, ParameterError):
                raise
            raise ParameterError(
                "envelope",
                f"{str(path)!r} is JSON but not an envelope written by uavland "
                f"({type(exc).__name__}: {exc})",
            ) from None


def _meta(settings: Mapping[str, Any], family: str, source: str) -> dict[str, Any]:
    keep = ("kind", "gear", "vz_mps", "dt_s", "duration_s", "version", "vehicle", "physics")
    return {
        "source": source,
        "family": family,
        "created_unix_s": time.time(),
        "uavland": __version__,
        **{k: settings[k] for k in keep if k in settings},
    }


def _pick_family(store: ResultStore, family: str | None) -> str:
    families = store.families()
    if not families:
        raise ParameterError("--db", f"{store.path!r} holds no results")
    if family is None:
        if len(families) > 1:
            listed = ", ".join(f"{f['family'][:12]} ({f['rows']} rows)" for f in families)
            raise ParameterError(
                "--family", f"the store holds {len(families)} families; pick one of: {listed}"
            )
        return str(families[0]["family"])
    found = [f["family"] for f in families if str(f["family"]).startswith(family)]
    if len(found) != 1:
        raise ParameterError(
            "--family",
            f"{family!r} matches {len(found)} of the store's families "
            f"({', '.join(str(f['family'])[:12] for f in families)})",
        )
    return str(found[0])


__all__ = ["FORMAT", "EnvelopeQuery", "LandingEnvelope"]
