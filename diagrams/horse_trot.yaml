# The horse trotting: diagonal pairs together, at the dog's trot scaled by Froude
# (2 m/s x sqrt(1.5 / 0.63) = 3.09 m/s).
name: horse_trot
extends: dog_trot.yaml
creature: creatures/horse.yaml
blocks:
  command: {params: {speed: [[0.0, "2.0 * ${froude}"]]}}
