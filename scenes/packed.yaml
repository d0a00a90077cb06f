# PDDLStream's `packed` (examples/pybullet/tamp): five 0.07 x 0.07 x 0.10 m
# blocks onto a 0.27 x 0.27 m plate; placements must leave room for the rest.
# Geometry as published (table 0.6 x 1.2 m, 0.73 m high; the blocks at least
# 5 cm apart and from the plate); placed for justin's reach: the plate stands
# 0.16 m nearer the robot than the table centre (PDDLStream's PR2 drives its
# base; justin stands still), and the blocks' poses were drawn once and fixed
# here, at yaw 0 (PDDLStream draws a yaw too: see docs/tamp.md).
description: PDDLStream's packed - five blocks onto a plate that barely holds them
robot: justin
goal: (and (on b1 plate) (on b2 plate) (on b3 plate) (on b4 plate) (on b5 plate))
objects:
  counter: {class: tamp_table, pose: {x: 0.78, y: 0, z: 0}}
  plate: {class: plate, on: counter, at: {x: 0.62, y: 0}}
  b1:    {class: tamp_block, on: counter, at: {x: 0.54, y: -0.24}}
  b2:    {class: tamp_block, on: counter, at: {x: 0.68, y: -0.27}}
  b3:    {class: tamp_block, on: counter, at: {x: 0.58, y: -0.37}}
  b4:    {class: tamp_block, on: counter, at: {x: 0.55, y: 0.24}}
  b5:    {class: tamp_block, on: counter, at: {x: 0.67, y: 0.30}}
