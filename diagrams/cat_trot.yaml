# The cat trotting: diagonal pairs together, at the dog's trot scaled by Froude
# (2 m/s x sqrt(0.28 / 0.63) = 1.33 m/s).
name: cat_trot
extends: dog_trot.yaml
creature: creatures/cat.yaml
blocks:
  command: {params: {speed: [[0.0, "2.0 * ${froude}"]]}}
