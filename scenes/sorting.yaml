# Sorting in clutter: two red and two blue blocks (0.05 x 0.05 x 0.08 m)
# stand among four cans on the counter; each block goes to the region of its
# colour (two 0.16 m mats). The cans are distractors: in the goal they are
# not mentioned, so the planner drops them (goal-relevance pruning), but the
# geometry keeps them: every grasp and placement is checked against them.
description: Sort coloured blocks from a cluttered table into their regions
robot: justin
goal: (and (on r1 red_mat) (on r2 red_mat) (on u1 blue_mat) (on u2 blue_mat))
objects:
  counter:  {class: tamp_table, pose: {x: 0.78, y: 0, z: 0}}
  red_mat:  {class: red_region, on: counter, at: {x: 0.60, y: -0.15}}
  blue_mat: {class: blue_region, on: counter, at: {x: 0.60, y: 0.15}}
  r1:       {class: red_block, on: counter, at: {x: 0.56, y: -0.40}}
  u1:       {class: blue_block, on: counter, at: {x: 0.57, y: 0.38}}
  r2:       {class: red_block, on: counter, at: {x: 0.68, y: -0.34, yaw: 90}}
  u2:       {class: blue_block, on: counter, at: {x: 0.68, y: 0.30}}
  can1:     {class: clutter_can, on: counter, at: {x: 0.60, y: -0.49}}
  can2:     {class: clutter_can, on: counter, at: {x: 0.56, y: -0.27}}
  can3:     {class: clutter_can, on: counter, at: {x: 0.67, y: 0.42}}
  can4:     {class: clutter_can, on: counter, at: {x: 0.53, y: 0.27}}
