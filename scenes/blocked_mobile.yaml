# PDDLStream's `blocked` as its mobile PR2 meets it: two 0.6 x 1.2 m tables
# 9 m apart (x = +4.5 m and -4.5 m), the robot starting at x = 2.5 m facing
# the first; on it a 0.6 x 0.6 m plate (y - 0.3 m) and a 0.07 x 0.07 x 0.14 m
# target in a U of walls open towards the robot (y + 0.3 m) with a blocker of
# its size 15 cm in front of it; side grasps; no spare targets (the blocker
# must be moved). kb/layouts.py (peer_blocked_apart).
description: PDDLStream's blocked for a mobile robot (two tables 9 m apart; the blocker must be moved first)
robot: pr2_mobile
goal: (on target wide_plate)
layout:
  draw: peer_blocked_apart
  table: {pr2_mobile: {x: 4.5, y: 0, z: 0}, justin_mobile: {x: 4.5, y: 0, z: 0}}
  robot: {pr2_mobile: {x: 2.5, y: 0, z: 0}, justin_mobile: {x: 2.5, y: 0, z: 0}}
