# The cat walking (diagrams/creatures/cat.yaml): the dog's walk with the cat's file; the base
# reads every size from the creature and scales its speeds and timings by Froude
# (sqrt(0.28 / 0.63): 0.4 m/s for the dog's 0.6 m/s).
name: cat_walk
extends: dog_walk.yaml
creature: creatures/cat.yaml
