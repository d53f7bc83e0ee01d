"""Collision bits of the scene's parts (one table for robots, people, props, the world and garments).

MuJoCo collides geoms a and b if ``contype_a & conaffinity_b`` or ``contype_b & conaffinity_a``:

=========  =========  ===========  ==============================================
part       contype    conaffinity  touches
=========  =========  ===========  ==============================================
world      1          1            world, robot (floor, tables, boxes, free objects)
robot      2          1 | 4 | 8    world, people, props (not itself)
person     4          2            the robot only (not its own parts, the floor or
                                   its props: a posed person is held kinematically)
prop       8          2            the robot only (mannequin stands, the chair)
garment    0          0            nothing (proxy geoms are drawn, never collide)
=========  =========  ===========  ==============================================
"""

from __future__ import annotations

WORLD_CONTYPE = 1
WORLD_CONAFFINITY = 1
ROBOT_CONTYPE = 2
PERSON_CONTYPE = 4
PROP_CONTYPE = 8
#: what the robot's geoms collide with: the world, people and props
ROBOT_CONAFFINITY = WORLD_CONTYPE | PERSON_CONTYPE | PROP_CONTYPE
#: people and props collide with the robot only
PERSON_CONAFFINITY = ROBOT_CONTYPE
PROP_CONAFFINITY = ROBOT_CONTYPE
