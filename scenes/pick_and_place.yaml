# The paper's Fig. 4: put the small bottle on the tray; the big bottle already
# stands in the middle of the tray (3 cm behind its centre) and blocks most of it.
#
# Why the run backtracks (paper Fig. 5): the small bottle stands turned by
# -135 degrees, so its first grasp (ring_180) takes it with the hand on its
# back-left; held that way, no free spot of the tray leaves room for the hand
# beside the big bottle, and the three placement samples fail. Its second
# grasp (hand on its left) cannot even be reached past the tray; the grasps
# with the hand between the robot and the bottle then find a placement.
description: Pick and place with geometric backtracking (paper Fig. 4 and 5)
robot: justin
goal: (on small_bottle tray)
objects:
  table:        {class: table, pose: {x: 0.85, y: 0, z: 0}}
  tray:         {class: tray, on: table, at: {x: 0.64, y: -0.06}}
  big_bottle:   {class: big_bottle, on: tray, at: {x: 0.67, y: -0.06}}
  small_bottle: {class: small_bottle, on: table, at: {x: 0.58, y: -0.42, yaw: -135}}
