# Walking over a bump (the paper's Figure 6): a smooth 12 cm ridge, 1.2 m wide.
name: dog_bump
extends: dog_walk.yaml
params:
  terrain: {kind: bump, height: 0.12, width: 1.2, center_x: 3.0}
simulation: {duration: 20.0}
