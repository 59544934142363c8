# The biped (creatures/biped.yaml) walking at the Froude-scaled 0.72 m/s: a line of support
# in double support, a point in single support, so the gait controller balances it by
# capture-point foot placement and weight shift (balance: capture; docs/creature-format.md,
# "Line and point support"). k_capture 1.2 places the feet a little beyond the capture
# point: with the double-support phases the LIP's own placement walks 10 % fast.
name: biped_walk
extends: dog_walk.yaml
creature: creatures/biped.yaml
blocks:
  gait: {params: {balance: capture, k_capture: 1.2}}
simulation: {duration: 20.0}
