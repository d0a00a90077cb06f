# Cut a ribbon stretched between two posts with a hedge shear held in both
# hands (paper Fig. 7).
description: Cut a ribbon with a hedge shear (tool use, two hands)
robot: justin
goal: (cut ribbon)
objects:
  table:       {class: table, pose: "0.85 0 0"}
  post_left:   {class: post, on: table, at: "0.8 0.24"}
  post_right:  {class: post, on: table, at: "0.8 -0.24"}
  ribbon:      {class: ribbon, pose: "0.8 0 1.04"}
  hedge_shear: {class: hedge_shear, on: table, at: "0.55 0.0"}
