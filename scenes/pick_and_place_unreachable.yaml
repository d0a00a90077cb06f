# A variant of the paper's Fig. 4 where the right arm cannot reach the small
# bottle: it stands in a shelf compartment (a cubby) that is open only on the
# robot's left. The bottle is nearer the right shoulder, so the planner first
# gives the job to the right arm; grounding finds no grasp that the right arm
# can reach past the cubby's walls and roof, writes
# (unreachable small_bottle right_arm) and the replanned solution uses the
# left arm, which reaches in from the open side.
description: Pick and place where the right arm cannot reach (replanning after an unreachable fact)
robot: justin
goal: (on small_bottle tray)
objects:
  table:        {class: table, pose: {x: 0.85, y: 0, z: 0}}
  tray:         {class: tray, on: table, at: {x: 0.60, y: 0.36}}
  cubby:        {class: cubby, on: table, at: {x: 0.65, y: -0.05}}
  small_bottle: {class: small_bottle, on: table, at: {x: 0.65, y: -0.05}}
