# Pour water into the bowl when the jug is missing (substitution by
# properties). The pour template belongs to _jug and needs of the container
# it pours from a grasp set for the hand, a capacity of at least 0.15 l and a
# mass of at most 1.5 kg (ontology/substitution.ttl). No jug is here: the cup
# (0.3 l, 0.2 kg) stands in for it and pours over its own rim.
description: Pour water from a cup into a bowl when there is no jug
robot: justin
goal: (filled bowl water)
objects:
  table: {class: table, pose: {x: 0.85, y: 0, z: 0}}
  bowl:  {class: bowl, on: table, at: {x: 0.6, y: 0.0}}
  cup:   {class: drinking_cup, on: table, at: {x: 0.58, y: -0.3}}
  water: {class: water}
facts:
  - (filled cup water)
