# The learning study of docs/sweeps.md: every run of a chain learns from the runs before it.
# pragmata sweep bench/learning.yaml -o out/learning              (with experience, as written here)
# pragmata sweep bench/learning.yaml --no-experience -o out/alone   (the same runs, each on its own)
problems:
  - {scene: ../scenes/pick_and_place_crowded.yaml, label: crowded}
  - {scene: ../scenes/pick_and_place.yaml, label: pick_and_place}
seeds: 0-7
settings: {execute: false}
experience: true
