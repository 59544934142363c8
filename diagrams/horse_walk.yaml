# The horse walking (diagrams/creatures/horse.yaml): the dog's walk with the horse's file; the
# base reads every size from the creature (the force limit from its 500 kg) and scales its
# speeds and timings by Froude (sqrt(1.5 / 0.63): 0.93 m/s for the dog's 0.6 m/s).
name: horse_walk
extends: dog_walk.yaml
creature: creatures/horse.yaml
