# PDDLStream's kitchen: cook the cabbage. Food is cooked by putting it on the
# stove, and only clean food is cooked; it is cleaned by putting it in the
# sink. `_food.clean` and `_food.cook` are templates written only in the
# ontology (ontology/objects/tamp.ttl) whose body is the existing place body.
# Stove and sink are flat surfaces here (see docs/tamp.md).
description: Clean the cabbage in the sink, then cook it on the stove
robot: justin
goal: (cooked cabbage)
objects:
  counter: {class: tamp_table, pose: {x: 0.78, y: 0, z: 0}}
  sink:    {class: sink, on: counter, at: {x: 0.62, y: -0.26}}
  stove:   {class: stove, on: counter, at: {x: 0.62, y: 0.02}}
  cabbage: {class: cabbage, on: counter, at: {x: 0.56, y: -0.48}}
