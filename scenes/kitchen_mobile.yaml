# PDDLStream's kitchen for a mobile robot: the counter with the cabbage, the
# sink and the stove on three tables metres apart (scenes/kitchen.yaml has them
# on one counter for a robot that stands still). Clean the cabbage in the sink,
# then cook it on the stove: the robot drives from counter to sink to stove.
description: Clean the cabbage in the sink, then cook it on the stove, on three counters metres apart (a mobile robot)
robot: pr2_mobile
goal: (cooked cabbage)
objects:
  counter:       {class: tamp_table, pose: {x: 0.78, y: 0, z: 0}}
  cabbage:       {class: cabbage, on: counter, at: {x: 0.62, y: -0.2}}
  sink_counter:  {class: tamp_table, pose: {x: 0.78, y: 3.0, z: 0}}
  sink:          {class: sink, on: sink_counter, at: {x: 0.72, y: 3.0}}
  stove_counter: {class: tamp_table, pose: {x: -2.5, y: 1.5, z: 0, yaw: 90}}
  stove:         {class: stove, on: stove_counter, at: {x: -2.5, y: 1.4}}
