# The paper's Fig. 4 pick and place on a PR2 (ontology/robots/pr2.ttl): the
# same objects as scenes/pick_and_place.yaml in the same places; only the small
# bottle stands turned by 135 degrees instead of -135, so that for the PR2's
# right arm the first grasps that reach it leave no placement beside the big
# bottle, and grounding backtracks into the pick for another grasp.
description: Pick and place with geometric backtracking on the PR2
robot: pr2
goal: (on small_bottle tray)
objects:
  table:        {class: table, pose: {x: 0.85, y: 0, z: 0}}
  tray:         {class: tray, on: table, at: {x: 0.64, y: -0.06}}
  big_bottle:   {class: big_bottle, on: tray, at: {x: 0.67, y: -0.06}}
  small_bottle: {class: small_bottle, on: table, at: {x: 0.58, y: -0.42, yaw: 135}}
