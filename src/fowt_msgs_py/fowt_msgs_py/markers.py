"""The turbine drawn for a 3D viewer (Foxglove, Lichtblick, RViz): plain shapes placed by
the platform pose, the rotor turned by its azimuth. No ROS here: the plant node copies
these parts into a visualization_msgs/MarkerArray on /fowt/markers.

Sizes: NREL 5-MW turbine (Jonkman et al. 2009: hub height 90 m, rotor diameter 126 m,
overhang 5 m upwind, tower top 87.6 m above still water) on the ITI Energy barge
(40 x 40 x 10 m). The barge box is centred on the platform reference point, so its marker
pose is the platform pose itself; the shaft tilt is left out.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .rotation import Quat, Vec3, quaternion_about, quaternion_product, rotate

CUBE, CYLINDER = "cube", "cylinder"
TOWER_TOP = 87.6          # m above still water
HUB = (-5.0, 0.0, 90.0)   # m, platform frame: 5 m upwind of the tower axis (x downwind)
ROTOR_DIAMETER = 126.0
BLADE_LENGTH = 61.5
BLADES = 3


class Part(NamedTuple):
    id: int
    name: str
    shape: str            # CUBE | CYLINDER (a cylinder's axis is its local z)
    position: Vec3        # m, world frame
    orientation: Quat
    scale: Vec3           # m: box edges, or cylinder diameter x, diameter y, length
    color: tuple[float, float, float, float]   # r, g, b, alpha in 0..1


# id, name, shape, offset in the platform frame [m], scale [m], colour
_FIXED = (
    (0, "barge", CUBE, (0.0, 0.0, 0.0), (40.0, 40.0, 10.0), (0.55, 0.55, 0.6, 1.0)),
    (1, "tower", CYLINDER, (0.0, 0.0, TOWER_TOP / 2), (5.0, 5.0, TOWER_TOP), (0.9, 0.9, 0.9, 1.0)),
    (2, "nacelle", CUBE, (2.0, 0.0, 89.35), (14.0, 4.0, 3.5), (0.95, 0.95, 0.95, 1.0)),
)


def turbine_parts(position: Vec3, orientation: Quat, azimuth: float) -> list[Part]:
    """Barge, tower, nacelle, rotor disc and blades in the world frame for a platform at
    `position` [m] / `orientation` (unit quaternion) with the rotor at `azimuth` [rad]."""
    def placed(offset: Vec3, local: Quat = (0.0, 0.0, 0.0, 1.0)) -> tuple[Vec3, Quat]:
        d = rotate(orientation, offset)
        return ((position[0] + d[0], position[1] + d[1], position[2] + d[2]),
                quaternion_product(orientation, local))

    parts = [Part(i, name, shape, *placed(offset), scale, color)
             for i, name, shape, offset, scale, color in _FIXED]
    # the rotor spins about the shaft (x); a cylinder's axis is z, turned onto x
    spin = quaternion_about((1.0, 0.0, 0.0), azimuth)
    disc = quaternion_product(spin, quaternion_about((0.0, 1.0, 0.0), math.pi / 2))
    parts.append(Part(3, "rotor", CYLINDER, *placed(HUB, disc), (ROTOR_DIAMETER, ROTOR_DIAMETER, 0.5),
                      (0.3, 0.5, 0.9, 0.35)))
    for b in range(BLADES):
        blade = quaternion_product(spin, quaternion_about((1.0, 0.0, 0.0), 2 * math.pi * b / BLADES))
        # a box from the hub outward along the blade's local z
        mid = rotate(blade, (0.0, 0.0, BLADE_LENGTH / 2))
        center = (HUB[0] + mid[0], HUB[1] + mid[1], HUB[2] + mid[2])
        parts.append(Part(4 + b, f"blade {b + 1}", CUBE, *placed(center, blade), (1.0, 3.0, BLADE_LENGTH),
                          (0.98, 0.98, 0.98, 1.0)))
    return parts
