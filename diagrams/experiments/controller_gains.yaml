# The body controller's damping ratio u and bandwidth w (§4: s/s_d = 1 / (s^2/w^2 +
# 2u s/w + 1); the paper's u = 0.707, w = 3.14 rad/s), walking at 0.6 m/s and then
# asked for 1.5 m/s (a ramp between 3 and 4 s, so the gait changes to a trot).
#
#   gaitflow sweep controller_gains --out runs/sweeps/controller_gains
name: controller_gains
description: body controller damping u and bandwidth w against speed tracking and falls
base: ../dog_walk.yaml
duration: 6.0
set:
  command.speed: [[0.0, 0.6], [3.0, 0.6], [4.0, 1.5]]
axes:
  controller.u: [0.3, 0.5, 0.707, 0.9, 1.2]
  controller.w: [1.5, 2.2, 3.14, 4.5, 6.5]
seeds: [0]
metrics:
  - fell
  - speed_error_pct
  - speed_error_max_pct
  - heading_error_rms_deg
  - min_body_clearance_m
  - jams
  - {lp_residual: lp_residual.mean}
timeout_s: 300
plots:
  - {heatmap: speed_error_pct, x: controller.w, y: controller.u, file: gains_speed_error.png}
  - {heatmap: fell, x: controller.w, y: controller.u, file: gains_fell.png}
  - {line: speed_error_pct, x: controller.w, by: controller.u, file: gains_speed_error_line.png}
