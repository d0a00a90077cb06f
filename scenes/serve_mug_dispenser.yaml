# Serve ketchup from the dispenser into a mug when there is no bowl
# (substitution by properties). The dispenser's serve fills a _bowl held under
# its nozzle and needs of it a mass of at most 1 kg and a fill frame
# (ontology/substitution.ttl, ontology/families.ttl). No bowl is here: the coffee mug
# (0.3 kg) stands in for it, held by its own grasp, filled at its own frame.
description: Serve ketchup with a dispenser into a mug when there is no bowl
robot: justin
goal: (filled coffee_mug ketchup)
objects:
  table:             {class: table, pose: {x: 0.85, y: 0, z: 0}}
  ketchup_dispenser: {class: ketchup_dispenser, on: table, at: {x: 0.84, y: -0.05}}
  coffee_mug:        {class: coffee_mug, on: table, at: {x: 0.6, y: -0.27}}
  ketchup:           {class: ketchup}
facts:
  - (filled ketchup_dispenser ketchup)
