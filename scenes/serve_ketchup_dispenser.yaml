# Serve ketchup from a dispenser: one hand holds the bowl under the nozzle,
# the other presses the pump (paper Fig. 6, bottom).
description: Serve ketchup with a dispenser (two hands)
robot: justin
goal: (filled bowl ketchup)
objects:
  table:             {class: table, pose: {x: 0.85, y: 0, z: 0}}
  ketchup_dispenser: {class: ketchup_dispenser, on: table, at: {x: 0.84, y: -0.05}}
  bowl:              {class: bowl, on: table, at: {x: 0.6, y: -0.27}}
  ketchup:           {class: ketchup}
facts:
  - (filled ketchup_dispenser ketchup)
