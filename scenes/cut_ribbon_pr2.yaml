# The same scene on the PR2 (ontology/robots/pr2.ttl); objects where scenes/cut_ribbon.yaml has them.
# Cut a ribbon stretched between two posts with a hedge shear held in both
# hands (paper Fig. 7). The shear lies on the table to the right, its handles
# towards the robot; the ribbon runs along y in front of the robot.
description: Cut a ribbon with a hedge shear (tool use, two hands)
robot: pr2
goal: (cut ribbon)
objects:
  table:       {class: table, pose: {x: 0.85, y: 0, z: 0}}
  post_left:   {class: post, on: table, at: {x: 0.95, y: 0.24}}
  post_right:  {class: post, on: table, at: {x: 0.95, y: -0.24}}
  ribbon:      {class: ribbon, pose: {x: 0.95, y: 0, z: 0.97}}
  hedge_shear: {class: hedge_shear, on: table, at: {x: 0.8, y: -0.3}}
