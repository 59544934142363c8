# Up and down a ramp of 15 degrees (the paper's Figure 6 is a dog walking up and down a
# ramp): the body controller holds the height above the ground under the c.o.g., and the
# posture follows the slope ("the dog's posture is automatically adjusted").
name: dog_ramp
extends: dog_walk.yaml
params:
  terrain: {kind: ramp_up_down, angle_deg: 15.0, x_start: 2.0, x_end: 4.5, plateau_length: 2.0}
simulation: {duration: 20.0}
