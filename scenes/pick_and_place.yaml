# The paper's Fig. 4: put the small bottle on the tray; the big bottle already
# stands in the middle of the tray and blocks most of it.
description: Pick and place with geometric backtracking (paper Fig. 4 and 5)
robot: justin
goal: (on small_bottle tray)
objects:
  table:        {class: table, pose: "0.85 0 0"}
  tray:         {class: tray, on: table, at: "0.62 -0.16"}
  big_bottle:   {class: big_bottle, on: tray, at: "0.62 -0.16"}
  small_bottle: {class: small_bottle, on: table, at: "0.58 -0.42"}
