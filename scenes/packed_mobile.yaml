# PDDLStream's `packed` as its mobile PR2 meets it: the 0.6 x 1.2 m table at
# the origin, the 0.27 m plate at its centre, five 0.07 x 0.07 x 0.10 m blocks
# at random poses and yaw drawn from the seed (kb/layouts.py, as in
# scenes/packed_peer.yaml), and the robot starting 1 m before the table's
# centre (the peer's base at x = -1.0 m). The base drives where it reaches.
description: PDDLStream's packed for a mobile robot (its layout drawn from the seed, the base 1 m from the table)
robot: pr2_mobile
goal: (and (on b1 plate) (on b2 plate) (on b3 plate) (on b4 plate) (on b5 plate))
layout:
  draw: peer_packed
  table: {pr2_mobile: {x: 0, y: 0, z: 0}, justin_mobile: {x: 0, y: 0, z: 0}}
  robot: {pr2_mobile: {x: -1.0, y: 0, z: 0}, justin_mobile: {x: -1.0, y: 0, z: 0}}
