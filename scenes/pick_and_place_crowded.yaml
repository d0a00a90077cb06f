# A variant of the paper's Fig. 4 where a bottle leaves no room: a medium bottle (the big
# one is too wide for the hand to take it) stands
# in the middle of a tray just big enough for one bottle, so no spot of the tray
# is free for the small bottle. Placing it there has no alternative at all; the
# place body names what covers the tray, grounding writes
# (obstructs medium_bottle small_bottle narrow_tray) and the replanned solution
# first takes the medium bottle off the narrow tray and puts it elsewhere (the side
# tray or the table).
description: Pick and place on a crowded tray (the obstacle must be moved first)
robot: justin
goal: (on small_bottle narrow_tray)
objects:
  table:        {class: table, pose: {x: 0.85, y: 0, z: 0}}
  narrow_tray:  {class: narrow_tray, on: table, at: {x: 0.62, y: -0.02}}
  side_tray:    {class: tray, on: table, at: {x: 0.60, y: 0.34}}
  medium_bottle: {class: medium_bottle, on: narrow_tray, at: {x: 0.62, y: -0.02}}
  small_bottle: {class: small_bottle, on: table, at: {x: 0.58, y: -0.42, yaw: -135}}
