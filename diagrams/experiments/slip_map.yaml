# Where the dog slips, jams or falls: ground friction against commanded speed, up a 10
# degree ramp (it starts on the level and reaches the slope at x = 0.5 m). The command
# climbs from 0.3 m/s to the point's speed at about 1 m/s^2; the gait controller walks
# or trots by speed. The force distributor knows the friction (the default mode keeps
# its forces in the friction pyramid), so what fails at low friction is the ground's
# clipping of the forces the posture and the slope need (tan 10 deg = 0.18).
#
#   gaitflow sweep slip_map --out runs/sweeps/slip_map
name: slip_map
description: falls, slips and jams over friction x speed on a 10 degree ramp
base: ../dog_walk.yaml
duration: 8.0
set:
  terrain: {kind: ramp, angle_deg: 10.0, x_start: 0.5, x_end: 30.0}
  friction: {kind: uniform, mu: "${mu}"}
  command.speed: [[0.0, 0.3], ["${speed}", "${speed}"]]
axes:
  mu: {range: [0.05, 1.0], num: 9, scale: log, round: 3}
  speed: {range: [0.3, 3.0], num: 10}
seeds: [0]
metrics:
  - fell
  - jams
  - slip_fraction
  - mean_speed
  - speed_error_pct
  - min_body_clearance_m
  - {lp_residual: lp_residual.mean}
timeout_s: 300
plots:
  - {heatmap: fell, x: speed, y: mu, file: slip_map_fell.png}
  - {heatmap: slip_fraction, x: speed, y: mu, file: slip_map_slip.png}
  - {heatmap: jams, x: speed, y: mu, file: slip_map_jams.png}
  - {line: mean_speed, x: speed, by: mu, file: slip_map_speed.png}
