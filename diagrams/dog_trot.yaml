# The dog trotting at 2 m/s on flat ground: diagonal pairs (LF with RH, RF with LH) move
# together, two feet down at a time; the body controller keeps the dynamic balance (§7).
name: dog_trot
extends: dog_walk.yaml
blocks:
  command: {params: {speed: [[0.0, 2.0]]}}
  gait: {params: {start_gait: 1}}
