# PDDLStream's "blocked" problem for justin: a target can stands in a U of
# three walls (static, open towards the robot), and a movable can stands 15 cm
# in front of it, in the opening. The only grasps of the target that pass the
# walls come in through the opening, where the blocker is; grounding finds
# every pick of the target failing on the walls or the blocker, blames the
# movable one and writes (obstructs blocker target table); the replanned
# solution puts the blocker on the tray first (not back on the table, where
# it was in the way), then the target beside it.
description: The blocked problem (a blocker in the opening must be moved first)
robot: justin
goal: (on target tray)
objects:
  table:     {class: table, pose: {x: 0.85, y: 0, z: 0}}
  walls:     {class: u_walls, on: table, at: {x: 0.66, y: -0.06}}
  target:    {class: can, on: table, at: {x: 0.66, y: -0.06}}
  blocker:   {class: can, on: table, at: {x: 0.51, y: -0.06}}
  tray:      {class: tray, on: table, at: {x: 0.60, y: 0.30}}
