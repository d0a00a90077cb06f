# scenes/blocked_mobile.yaml with PDDLStream's default spare: one more target
# block (s1) drawn from the seed at a random pose and yaw on the second table,
# 7 m behind the robot (kb/layouts.py, peer_blocked_spare). The peer's goal is
# "some target on the plate" and its planner fetches the spare rather than move
# the blocker; pragmata's goals name objects, so this goal names the spare:
# the robot drives 7 m to the far table, picks s1, drives 9 m back and places it.
description: PDDLStream's blocked with a spare target on a table 9 m away (fetch the spare)
robot: pr2_mobile
goal: (on s1 wide_plate)
layout:
  draw: peer_blocked_spare
  table: {pr2_mobile: {x: 4.5, y: 0, z: 0}, justin_mobile: {x: 4.5, y: 0, z: 0}}
  robot: {pr2_mobile: {x: 2.5, y: 0, z: 0}, justin_mobile: {x: 2.5, y: 0, z: 0}}
