# The three-legged dog (creatures/tripod_dog.yaml) walking at 0.6 m/s: with one leg up the
# support is a line of two feet, so the gait controller balances it (balance: capture). The
# clock waits at most 0.03 s for a weight shift (longer, the stance feet run out of reach
# behind), and the speed error's integral raises the body's command: over the fore feet's
# line, ahead of the c.o.g., the pendulum brakes the body (docs/creature-format.md).
name: tripod_dog_walk
extends: dog_walk.yaml
creature: creatures/tripod_dog.yaml
blocks:
  gait: {params: {balance: capture, max_wait: 0.03, k_body_speed_integral: 2.0}}
simulation: {duration: 20.0}
