# Walking over seeded random rough terrain, 3 cm standard deviation, level where it starts.
name: dog_rough
extends: dog_walk.yaml
params:
  terrain: {kind: rough, std: 0.03, correlation_length: 0.4, seed: 7, extent: [-3.0, 20.0, -5.0, 5.0],
            resolution: 0.05, flat_region: [-3.0, 1.0, -5.0, 5.0]}
simulation: {duration: 20.0}
