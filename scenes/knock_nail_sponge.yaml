# Knock in a nail with only a sponge at hand: the sponge is graspable and
# flat, but its mass (0.02 kg) and elastic modulus (0.1 MPa) fall short of what
# the knock needs (ontology/substitution.ttl), so nothing stands in for the
# missing hammer and there is no plan; the message names both properties.
description: Knock a nail with only a sponge at hand (refused)
robot: justin
goal: (knocked nail)
objects:
  table:  {class: table, pose: "0.85 0 0"}
  nail:   {class: nail, on: table, at: "0.6 0.05"}
  sponge: {class: sponge, on: table, at: "0.6 -0.25"}
