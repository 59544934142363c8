# The dog of dog_walk steered by the user (§3: "a simulated visual system or the user
# determined the values for the desired velocity and heading"): gait.UserCommand takes
# the place of the motion command, its desired speed and heading set while it runs
# (gaitflow live: the arrow keys or W/A/S/D; a stepping session's set_input). Standing
# until told to go. The live: knobs are what the page may change.
name: dog_live
extends: dog_walk.yaml
blocks:
  command: {type: gait.UserCommand, params: {speed: 0.0, heading: 0.0, max_speed: 2.5, period: 0.005}}
  # below 5 cm/s (command and body) the dog stands, every foot down, instead of stepping in place
  gait: {params: {stand_speed: 0.05}}
log: [command.speed, command.a_d, command.yaw_rate_d]
live:
  - controller.u: [0.1, 2.0]
  - controller.w: [0.5, 12.0]
  - lp.mode: [friction, paper]
  - lp.weights.0: [0.0, 20.0]
  - lp.weights.1: [0.0, 20.0]
  - lp.weights.2: [0.0, 20.0]
  - lp.weights.3: [0.0, 20.0]
  - lp.weights.4: [0.0, 20.0]
  - lp.weights.5: [0.0, 20.0]
  - terrain.friction.mu: [0.05, 1.5]
  - gait.creature.gaits.walk.speed.1: [0.2, 3.0]
  # the walk's stride frequency at zero speed: the creature's 0.5 Hz gives 1.5 s stances in
  # which the body drifts out of the hips' reach (jams); 1.2 steps in place without drifting
  - gait.creature.gaits.walk.frequency.0: [0.3, 2.0]
  - gait.creature.gaits.trot.speed.0: [0.2, 3.0]
  - gait.stand_speed: [0.0, 0.5]
  - command.max_speed: [0.0, 4.0]
  - command.max_accel: [0.1, 3.0]
  # speed x turn rate: above about 2 m/s^2 a trot in a tight turn rolls over outward
  - command.max_lateral_accel: [0.2, 4.0]
simulation: {duration: 60.0}
