# The dispenser serve on the PR2 (ontology/robots/pr2.ttl): the objects of
# scenes/serve_ketchup_dispenser.yaml, the dispenser 12 cm nearer (at 0.84 m the
# PR2 cannot press its pump from above with the bowl held under the nozzle).
# Serve ketchup from a dispenser: one hand holds the bowl under the nozzle,
# the other presses the pump (paper Fig. 6, bottom).
description: Serve ketchup with a dispenser (two hands)
robot: pr2
goal: (filled bowl ketchup)
objects:
  table:             {class: table, pose: {x: 0.85, y: 0, z: 0}}
  ketchup_dispenser: {class: ketchup_dispenser, on: table, at: {x: 0.72, y: -0.05}}
  bowl:              {class: bowl, on: table, at: {x: 0.6, y: -0.27}}
  ketchup:           {class: ketchup}
facts:
  - (filled ketchup_dispenser ketchup)
