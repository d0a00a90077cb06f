# A non-monotonic problem (Lagriffoul et al., RA-L 2018, docs/tamp.md) for
# justin: the blocker already stands on its goal position (a spot the size of
# its footprint), in the opening of a U of three static walls, in front of the
# target. The target's goal is PDDLStream's 0.27 m plate, on the right arm's
# side (at blocked's tray, on the far side, the right arm reached across to
# take the blocker back and failed in 15 of 20 seeds). The only grasps of the
# target that pass the walls come in through the opening, where the blocker
# is: grounding finds every pick of the target failing on the walls or the
# blocker and writes (obstructs blocker target table); the replanned solution takes the
# blocker away to the plate (a goal that already holds is undone), takes the
# target out to the plate, and only then puts the blocker back on its spot.
description: A non-monotonic problem (the blocker must leave its goal and come back)
robot: justin
goal: (and (on target plate) (on blocker spot))
objects:
  table:     {class: table, pose: {x: 0.85, y: 0, z: 0}}
  walls:     {class: u_walls, on: table, at: {x: 0.66, y: -0.06}}
  target:    {class: can, on: table, at: {x: 0.66, y: -0.06}}
  spot:      {class: goal_spot, on: table, at: {x: 0.51, y: -0.06}}
  blocker:   {class: can, on: spot, at: {x: 0.51, y: -0.06}}
  plate:     {class: plate, on: table, at: {x: 0.62, y: -0.38}}
