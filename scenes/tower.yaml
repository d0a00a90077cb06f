# A tower of three blocks in a given order: b3 on b2 on b1, all three standing
# apart on the counter at the start. Blocks are p:stack_block (0.06 m cubes of
# the _block family): a block's top face is its support area, derived from
# its shape; `clear` says that it stands somewhere and nothing stands on it.
# (Starting with b1 on b3 needs an unstack first; docs/tamp.md says why
# pyperplan's plan for that start fails in geometry.)
description: Stack three blocks in a given order
robot: justin
goal: (and (on b2 b1) (on b3 b2))
objects:
  counter: {class: tamp_table, pose: {x: 0.78, y: 0, z: 0}}
  b1:      {class: stack_block, on: counter, at: {x: 0.60, y: -0.22}}
  b2:      {class: stack_block, on: counter, at: {x: 0.56, y: -0.36}}
  b3:      {class: stack_block, on: counter, at: {x: 0.64, y: 0.20}}
facts:
  - (clear b1)
  - (clear b2)
  - (clear b3)
