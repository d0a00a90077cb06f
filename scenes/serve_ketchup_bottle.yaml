# Serve ketchup into the bowl from a plastic squeeze bottle (paper Fig. 6, top).
description: Serve ketchup with a squeeze bottle (one hand)
robot: justin
goal: (filled bowl ketchup)
objects:
  table:          {class: table, pose: {x: 0.85, y: 0, z: 0}}
  bowl:           {class: bowl, on: table, at: {x: 0.6, y: 0.0}}
  ketchup_bottle: {class: ketchup_bottle, on: table, at: {x: 0.58, y: -0.3}}
  ketchup:        {class: ketchup}
facts:
  - (filled ketchup_bottle ketchup)
