# A trot across an icy patch (mu = 0.1 between x = 10 m and x = 16 m). The dog does not
# know the ice is there: its force distributor assumes the friction it is used to (0.8),
# so the ground clips the forces it asks for (eq. 9), feet slip, hips leave their
# operational range and legs jam (state 3 of Figure 4), then recover.
name: dog_ice
extends: dog_walk.yaml
params:
  friction: {kind: patch, mu_inside: 0.1, mu_outside: 0.8, x_min: 10.0, x_max: 16.0}
blocks:
  command: {params: {speed: [[0.0, 2.0]]}}
  gait: {params: {start_gait: 1}}
  mu_assumed: {type: sources.Constant, params: {k: [0.8, 0.8, 0.8, 0.8]}}
connections:
  - mu_assumed.y -> lp.mu
simulation: {duration: 20.0}
