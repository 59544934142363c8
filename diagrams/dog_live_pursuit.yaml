# The chase of dog_pursuit (§8) live: the dog hunts the red ball by its simulated vision
# while the user puts the ball somewhere else with a click on the ground (gaitflow live;
# a stepping session's set_input("ball", [x, y])), and turns the knobs below.
name: dog_live_pursuit
extends: dog_pursuit.yaml
live:
  - planner.max_speed: [0.0, 3.0]
  - planner.gain: [0.1, 2.0]
  - controller.u: [0.1, 2.0]
  - controller.w: [0.5, 12.0]
  - lp.mode: [friction, paper]
  - terrain.friction.mu: [0.05, 1.5]
  - gait.creature.gaits.walk.speed.1: [0.2, 3.0]
  - gait.creature.gaits.trot.speed.0: [0.2, 3.0]
simulation: {duration: 120.0}
