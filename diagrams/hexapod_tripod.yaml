# The hexapod creature with the same blocks as the dog: only the creature file differs.
# At 0.3 m/s it walks with its tripod gait (L1, R2, L3 against R1, L2, R3).
name: hexapod_tripod
extends: dog_walk.yaml
creature: creatures/hexapod.yaml
blocks:
  command: {params: {speed: [[0.0, 0.3]]}}
  gait: {params: {start_gait: 1}}
  lp: {params: {f_max: 100.0}}
