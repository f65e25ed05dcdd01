"""Land the paper's UAV on ground of your own: a Terrain subclass and a seeded boulder field.

A terrain is any subclass of :class:`uavland.terrain.Terrain` with ``height``, ``gradient`` and
``describe``. The compiled engine has exact forms for flat ground, steps, slopes and one
heightfield; any other terrain is sampled into a heightfield (1 cm by default, over the
vehicle's footprint plus 1 m), and the sampling error is in the trajectory's metadata.
Run: ``python examples/user_terrain.py [--seed 7]``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

import uavland as ul
from uavland.terrain import Terrain


@dataclass(frozen=True)
class Bumps(Terrain):
    """Egg-box bumps: h = A sin(k x) cos(k y), k = 2 pi / wavelength."""

    amplitude_m: float = 0.02  # [m]
    wavelength_m: float = 0.8  # [m]

    def height(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        k = 2.0 * math.pi / self.wavelength_m
        return np.asarray(self.amplitude_m * np.sin(k * np.asarray(x)) * np.cos(k * np.asarray(y)))

    def gradient(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        k = 2.0 * math.pi / self.wavelength_m
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.empty((*xa.shape, 2))
        out[..., 0] = self.amplitude_m * k * np.cos(k * xa) * np.cos(k * ya)
        out[..., 1] = -self.amplitude_m * k * np.sin(k * xa) * np.sin(k * ya)
        return out

    def describe(self) -> str:
        return f"bumps of {self.amplitude_m} m every {self.wavelength_m} m"


parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--seed", type=int, default=7, help="seed of the boulder field")
parser.add_argument("--vz", type=float, default=1.0, help="descent speed at touchdown [m/s]")
args = parser.parse_args()

boulders = ul.Heightfield.boulders(
    args.seed,
    count=25,
    radius_range_m=(0.15, 0.4),  # [m]
    height_range_m=(0.01, 0.03),  # [m]
    extent_m=3.0,  # [m]
)
for terrain in (Bumps(), boulders):
    print(f"drop at {args.vz} m/s on {terrain.describe()}")
    try:
        result = ul.drop_test(None, terrain, vz=args.vz, duration=1.0)
    except ul.AdaptationError as exc:  # a boulder's flank steeper than the adaptive gear takes
        print(f"  adaptive gear: {exc}; landing with the conventional gear")
        result = ul.drop_test(None, terrain, vz=args.vz, duration=1.0, gear="conventional")
    m = result.metrics
    sampling = result.trajectory.meta.get("terrain_sampling")
    if sampling is None:
        print("  the engine uses the heightfield as it is (no sampling)")
    else:
        print(
            f"  sampled every {sampling['resolution_m']} m on {sampling['nodes'][0]} x "
            f"{sampling['nodes'][1]} nodes: height error <= {sampling['height_error_m']:.2g} m"
        )
    print(
        f"  touchdown {m['touchdown_time_s']:.3f} s, peak normal force "
        f"{max(m['peak_normal_force_n']):.0f} N, overturned: {m['overturned']}, least "
        f"stability distance {m['min_stability_distance_m']:.3f} m"
    )
