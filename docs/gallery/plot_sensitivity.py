"""
The flat-ground boundary's sensitivity
======================================

How far each unknown of the model moves the boundary on flat ground, each varied on its own
from the calibrated baseline (:doc:`/validation`). The table is the committed output of

.. code-block:: console

   uavland sensitivity --vary friction.mu_s=1.2,2,3,5,10 \\
       --vary absorber.stiffness=5e3,1e4,4e4,1e5 --vary absorber.damping=100,1000 \\
       --vary vehicle.fuselage_com_z=0.1,0.2,0.3,0.4,0.6 \\
       --csv docs/_generated/sensitivity_flat.csv

(``make generated``, about 4 min on two cores): a scan by 0.25 m/s, then a bisection to
0.01 m/s, up to 6 m/s. The docs build draws it and runs none of it. A triangle at the top of
a panel is a value for which nothing overturned within the 6 m/s searched; the open one is
the calibrated baseline's value (:meth:`uavland.physics.Physics.paper`, the paper's vehicle),
where nothing overturns either.
"""

import csv
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.ticker import FormatStrFormatter, NullFormatter

import uavland as ul
from uavland.paper import target

# sphinx-gallery runs this script in docs/gallery/
rows = list(csv.DictReader(Path("../_generated/sensitivity_flat.csv").open()))
baseline = rows[0]  # the calibrated physics (no parameter changed)
SEARCHED = 6.0  # [m/s] the largest speed searched
PAPER = target("stability_boundary.vy_boundary_at_0deg_mps")[1]  # [m/s]


def baseline_value(parameter: str) -> float:
    """The calibrated baseline's value of ``group.field``."""
    group, _, name = parameter.partition(".")
    owner = ul.VehicleParams() if group == "vehicle" else getattr(ul.Physics.paper(), group)
    return float(getattr(owner, name))


PANELS = {
    "friction.mu_s": ("static friction coefficient mu_s [-]", "log"),
    "absorber.stiffness": ("absorber stiffness [N/m]", "log"),
    "absorber.damping": ("absorber damping [N s/m]", "log"),
    "vehicle.fuselage_com_z": ("fuselage centre of mass above the body origin [m]", "linear"),
}

fig = Figure(figsize=(11.0, 7.5), layout="constrained")
axes = fig.subplots(2, 2, sharey=True).ravel()
for ax, (parameter, (label, scale)) in zip(axes, PANELS.items(), strict=True):
    mine = [r for r in rows if r["parameter"] == parameter]
    x = [float(r["value"]) for r in mine]
    found = [(float(r["value"]), float(r["boundary_mps"])) for r in mine if r["boundary_mps"]]
    none = [float(r["value"]) for r in mine if not r["boundary_mps"]]
    if found:
        ax.plot(*zip(*found, strict=True), "o-", color="C0", label="boundary (first overturn)")
    if none:
        ax.plot(
            none,
            [SEARCHED] * len(none),
            "^",
            color="C2",
            ms=9,
            label=f"nothing overturned up to {SEARCHED:g} m/s",
        )
    if not baseline["boundary_mps"]:
        ax.plot(
            [baseline_value(parameter)],
            [SEARCHED],
            "^",
            color="C2",
            mfc="none",
            ms=9,
            label="baseline: nothing overturned",
        )
    ax.axhline(PAPER, color="k", ls="--", lw=1.0, label=f"paper: {PAPER:g} m/s")
    ax.set_xscale(scale)
    if scale == "log":  # the values themselves as ticks, in plain numbers
        ax.set_xticks(sorted({*x, baseline_value(parameter)}))
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(label)
    ax.set_ylim(0.0, SEARCHED + 0.5)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", loc="lower right")
for ax in axes[::2]:
    ax.set_ylabel("flat-ground boundary vy [m/s]")
fig.suptitle("Flat-ground stability boundary at 1.5 m/s descent, one parameter varied at a time")

# %%
# The rows, as ``uavland sensitivity`` printed them:

print(Path("../_generated/sensitivity_flat.txt").read_text())
