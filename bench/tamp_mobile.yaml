# The mobile TAMP table (docs/mobile.md): PDDLStream's packed and blocked in their own layout, blocked with a
# spare target, the kitchen on three counters and the fetch across two rooms, on the two mobile robots, 20 seeds,
# each run as `pragmata run` does it (physics executed).
# Run it with `python bench/tamp_bench.py --sweep bench/tamp_mobile.yaml` or `pragmata sweep bench/tamp_mobile.yaml`.
problems:
  - {scene: ../scenes/packed_mobile.yaml, label: packed-mobile, set: {placement: packing}}
  - {scene: ../scenes/blocked_mobile.yaml, label: blocked-mobile}  # the blocker must be moved first
  - {scene: ../scenes/blocked_mobile_spare.yaml, label: blocked-mobile-spare}  # the goal names the spare
  - {scene: ../scenes/kitchen_mobile.yaml, label: kitchen-mobile}
  - {scene: ../scenes/two_rooms.yaml, label: two-rooms}
robots: [justin_mobile, pr2_mobile]
seeds: 20
run: {max_replans: 3}
