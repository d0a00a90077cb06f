# PDDLStream's `packed` as the peer draws it: the plate at the centre of a
# 0.6 x 1.2 m table, five 0.07 x 0.07 x 0.10 m blocks at random poses and yaw,
# at least 5 cm apart and from the plate, a new layout per seed (kb/layouts.py,
# docs/tamp.md "Drawn layouts"). The robots' bases stand still (the peer's PR2
# drives to the table): the table stands where each robot reaches it.
description: PDDLStream's packed, its layout drawn from the seed
robot: justin
goal: (and (on b1 plate) (on b2 plate) (on b3 plate) (on b4 plate) (on b5 plate))
layout:
  draw: peer_packed
  table: {justin: {x: 0.70, y: 0, z: 0}, pr2: {x: 0.69, y: 0, z: 0}, panda: {x: 0.55, y: -0.15, z: 0}}
