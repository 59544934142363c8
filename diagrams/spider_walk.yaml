# The eight-legged robot spider (creatures/spider.yaml) with the same blocks as the dog:
# only the creature file differs. At 0.2 m/s it walks with its alternating tetrapod gait
# (L1, R2, L3, R4 against R1, L2, R3, L4), four feet down at every phase: statically
# stable. Its legs sprawl: the knees high above and outside the hips (bend: outward).
name: spider_walk
extends: dog_walk.yaml
creature: creatures/spider.yaml
blocks:
  command: {params: {speed: [[0.0, 0.2]]}}
  gait: {params: {start_gait: 1}}
simulation: {duration: 20.0}
