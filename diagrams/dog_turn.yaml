# Walking and trotting in circles: the heading command turns at a constant rate, so the
# gait controller places the feet sideways as well as forward (§7). Walk at 0.6 m/s
# turning 0.3 rad/s, then a 90 degree heading step, then a trot at 1.8 m/s turning 0.5 rad/s.
name: dog_turn
extends: dog_walk.yaml
blocks:
  command:
    params:
      speed: [[0.0, 0.6], [10.0, 0.6], [12.0, 1.8], [24.0, 1.8]]
      heading: [[0.0, 0.0], [2.0, 0.0], [8.0, 1.8], [8.001, 3.3708], [12.0, 3.3708], [24.0, 9.3708]]
simulation: {duration: 24.0}
