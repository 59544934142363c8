# The same chase over seeded rough ground (3 cm) with a slippery patch (mu 0.3) in the
# middle of the field: feet slip and jam there, and the chase goes on.
name: dog_pursuit_terrain
extends: dog_pursuit.yaml
params:
  terrain: {kind: rough, std: 0.03, correlation_length: 0.5, seed: 11, extent: [-20.0, 20.0, -20.0, 20.0],
            resolution: 0.05, flat_region: [-1.5, 1.5, -1.5, 1.5]}
  friction: {kind: patch, mu_inside: 0.3, mu_outside: 0.8, x_min: 3.0, x_max: 7.0, y_min: -4.0, y_max: 4.0}
