# Knock in a nail when there is no hammer (substitution by properties, the
# paper's future work). The knock template belongs to _hammer and needs of the
# object it acts on a grasp set for the hand, a mass of at least 0.3 kg, an
# elastic modulus of at least 1 GPa and a flat face at least 2 cm wide
# (ontology/substitution.ttl). No hammer is here: the stone meets every need
# and stands in for it; the sponge is refused (too light, too soft).
description: Knock a nail in with a stone when no hammer is present
robot: justin
goal: (knocked nail)
objects:
  table:  {class: table, pose: {x: 0.85, y: 0, z: 0}}
  nail:   {class: nail, on: table, at: {x: 0.6, y: 0.05}}
  stone:  {class: stone, on: table, at: {x: 0.6, y: -0.25}}
  sponge: {class: sponge, on: table, at: {x: 0.65, y: 0.3}}
