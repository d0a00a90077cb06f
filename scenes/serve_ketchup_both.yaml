# Polymorphism (paper section IV): a squeeze bottle and a dispenser both serve
# ketchup. A dual-arm robot may use either; a single-arm robot only the bottle
# (`_dispenser.serve` needs two manipulators).
description: Serve ketchup with a squeeze bottle or a dispenser, whichever the robot can use
robot: justin
goal: (filled bowl ketchup)
objects:
  table:             {class: table, pose: {x: 0.85, y: 0, z: 0}}
  ketchup_dispenser: {class: ketchup_dispenser, on: table, at: {x: 0.84, y: -0.05}}
  bowl:              {class: bowl, on: table, at: {x: 0.6, y: -0.27}}
  ketchup_bottle:    {class: ketchup_bottle, on: table, at: {x: 0.6, y: 0.3}}
  ketchup:           {class: ketchup}
facts:
  - (filled ketchup_dispenser ketchup)
  - (filled ketchup_bottle ketchup)
