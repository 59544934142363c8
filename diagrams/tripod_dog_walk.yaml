# The three-legged dog (creatures/tripod_dog.yaml) walking at 0.6 m/s: with one leg up the
# support is a line of two feet, so the gait controller balances it (balance: capture).
name: tripod_dog_walk
extends: dog_walk.yaml
creature: creatures/tripod_dog.yaml
blocks:
  gait: {params: {balance: capture}}
simulation: {duration: 20.0}
