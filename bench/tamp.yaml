# The TAMP table (docs/tamp.md): the field's problems x 3 robots x 20 seeds, each run as its task script does it.
# Run it with `pragmata sweep bench/tamp.yaml --workers 2 --out results/` or `python bench/tamp_bench.py`.
problems:
  - {scene: ../scenes/kitchen.yaml, label: kitchen}
  - {scene: ../scenes/packed.yaml, label: packed, set: {placement: packing}}
  - {scene: ../scenes/sorting.yaml, label: sorting}
  - {scene: ../scenes/tower.yaml, label: tower}
  - {scene: ../scenes/packed.yaml, label: packed-uniform}  # the uniform sampler of the paper scenes
  - {scene: ../scenes/blocked.yaml, label: blocked}  # the blocker must be moved first (closing the loop)
  - {scene: ../scenes/nonmonotonic.yaml, label: nonmonotonic}  # Lagriffoul et al.: the blocker leaves its goal and comes back
  - {scene: ../scenes/packed_peer.yaml, label: packed-peer, set: {placement: packing}}  # the peer's layout, drawn per seed
  - {scene: ../scenes/blocked_peer.yaml, label: blocked-peer}  # the peer's geometry: boxes, walls 0.30 m apart
robots: [justin, pr2, panda]
seeds: 20
run: {max_replans: 3}
