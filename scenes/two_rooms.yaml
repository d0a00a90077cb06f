# Fetch and serve across two rooms (a mobile robot): a partition wall at
# x = -1.5 m divides the floor, its two 4.4 m segments (ontology/objects/rooms.ttl)
# leaving a 1.2 m door at y = -0.6 .. 0.6 and reaching the base's bounds
# (pc:baseBounds, -5 .. 5 m), so the only way between the rooms is the door.
# The robot starts in the first room (at its pc:basePose, near the origin);
# the block stands on a table in the second room, the plate on a table in the
# first. Nothing about the floor is drawn by hand: the base's planner avoids
# the walls' and tables' collision shapes.
description: Fetch a block from a table in the next room and serve it on a plate in this one (through a door)
robot: pr2_mobile
goal: (on b1 plate)
objects:
  wall_south: {class: partition_wall, pose: {x: -1.5, y: -2.8, z: 0}}
  wall_north: {class: partition_wall, pose: {x: -1.5, y: 2.8, z: 0}}
  table_b:    {class: tamp_table, pose: {x: -3.6, y: -2.0, z: 0}}
  b1:         {class: tamp_block, on: table_b, at: {x: -3.45, y: -2.1}}
  table_a:    {class: tamp_table, pose: {x: 1.2, y: 2.2, z: 0, yaw: 90}}
  plate:      {class: plate, on: table_a, at: {x: 1.2, y: 2.05}}
