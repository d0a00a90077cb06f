# A mobile PR2 (ontology/robots/pr2.ttl, pr2_mobile; or --robot justin_mobile) fetches a block from one
# table and puts it on a plate on a second table 3 m away. The plate is out of
# reach from where the robot stands: grounding finds no placement there,
# samples base poses around the plate (nearest first), drives there with its
# arms in their travel pose and places the block. PDDLStream's tables (0.6 x
# 1.2 m, 0.73 m high) and block (0.07 x 0.07 x 0.10 m, top grasps).
description: Fetch a block from one table and place it on a plate on a table 3 m away (a mobile robot)
robot: pr2_mobile
goal: (on b1 plate)
objects:
  table1: {class: tamp_table, pose: {x: 0.78, y: 0, z: 0}}
  b1:     {class: tamp_block, on: table1, at: {x: 0.58, y: -0.2}}
  table2: {class: tamp_table, pose: {x: 0.78, y: 3, z: 0}}
  plate:  {class: plate, on: table2, at: {x: 0.7, y: 3}}
