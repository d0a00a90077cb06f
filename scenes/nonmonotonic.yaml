# A non-monotonic problem (Lagriffoul et al., RA-L 2018, docs/tamp.md) for
# justin: the blocker already stands on its goal position (a spot the size of
# its footprint), in the opening of a U of three static walls, in front of the
# target. The target's goal is the tray. The only grasps of the target that
# pass the walls come in through the opening, where the blocker is: grounding
# finds every pick of the target failing on the walls or the blocker and
# writes (obstructs blocker target table); the replanned solution takes the
# blocker away (a goal that already holds is undone), takes the target out to
# the tray, and only then puts the blocker back on its spot.
description: A non-monotonic problem (the blocker must leave its goal and come back)
robot: justin
goal: (and (on target tray) (on blocker spot))
objects:
  table:     {class: table, pose: "0.85 0 0"}
  walls:     {class: u_walls, on: table, at: "0.66 -0.06"}
  target:    {class: can, on: table, at: "0.66 -0.06"}
  spot:      {class: goal_spot, on: table, at: "0.51 -0.06"}
  blocker:   {class: can, on: spot, at: "0.51 -0.06"}
  tray:      {class: tray, on: table, at: "0.60 0.30"}
