# PDDLStream's `blocked` with its geometry: a 0.07 x 0.07 x 0.14 m target in a
# U of walls 0.30 m apart open towards the robot, a blocker of its size 15 cm in
# front of it, a 0.6 x 0.6 m plate beside; side grasps; no spare targets (the
# blocker must be moved). kb/layouts.py, docs/tamp.md "Drawn layouts".
description: PDDLStream's blocked with its geometry (the blocker must be moved first)
robot: justin
goal: (on target wide_plate)
layout:
  draw: peer_blocked
  table: {justin: {x: 0.70, y: 0, z: 0}, pr2: {x: 0.72, y: 0, z: 0}, panda: {x: 0.55, y: -0.15, z: 0}}
