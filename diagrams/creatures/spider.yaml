# An eight-legged robot spider (3 kg): sprawled legs of four segments (coxa, femur, tibia,
# tarsus) that rise from the body sideways, the knees high above and outside the hips,
# and come down to feet far out to the sides (bend: outward). Legs front to back on each
# side (L1 R1 ... L4 R4). Gaits: a wave (one leg of each side up at a time, back to front)
# and the alternating tetrapod (L1 R2 L3 R4 against R1 L2 R3 L4).
name: spider
description: an eight-legged robot spider, 3 kg, legs in four segments, sprawled
body:
  mass: 3.0
  inertia: [0.012, 0.026, 0.034]
  size: [0.30, 0.18, 0.08]
  height: 0.10
legs:
  - {name: L1, hip: [0.10, 0.07, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [0.10, 0.17],
     joint_limits: &limits {hip_pitch: [0.2, 3.4], hip_yaw: [-1.2, 1.2], knee: [-2.8, 0.0], ankle: [-2.8, 0.0], paw: [-2.5, 2.5]},
     reach: &reach {forward: 0.07, backward: 0.07, lateral: 0.04}}
  - {name: R1, hip: [0.10, -0.07, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [0.10, -0.17],
     joint_limits: *limits, reach: *reach}
  - {name: L2, hip: [0.035, 0.09, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [0.03, 0.20],
     joint_limits: *limits, reach: *reach}
  - {name: R2, hip: [0.035, -0.09, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [0.03, -0.20],
     joint_limits: *limits, reach: *reach}
  - {name: L3, hip: [-0.035, 0.09, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [-0.03, 0.20],
     joint_limits: *limits, reach: *reach}
  - {name: R3, hip: [-0.035, -0.09, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [-0.03, -0.20],
     joint_limits: *limits, reach: *reach}
  - {name: L4, hip: [-0.10, 0.07, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [-0.10, 0.17],
     joint_limits: *limits, reach: *reach}
  - {name: R4, hip: [-0.10, -0.07, 0.0], segments: [0.04, 0.12, 0.13, 0.05], bend: outward, stance_offset: [-0.10, -0.17],
     joint_limits: *limits, reach: *reach}
head: {neck_base: [0.15, 0.0, 0.01], neck_length: 0.0, head_length: 0.06, neck_pitch: 0.0, ears: false}
tail: {base: [-0.15, 0.0, 0.0], length: 0.0, pitch: 0.0}
gaits:
  wave: {duty: 0.75, phase: {L4: 0.0, L3: 0.25, L2: 0.5, L1: 0.75, R4: 0.5, R3: 0.75, R2: 0.0, R1: 0.25},
         speed: [0.0, 0.12], frequency: [0.8, 2.0]}
  tetrapod: {duty: 0.5, phase: {L1: 0.0, R2: 0.0, L3: 0.0, R4: 0.0, R1: 0.5, L2: 0.5, R3: 0.5, L4: 0.5},
             speed: [0.08, 0.6], frequency: [1.2, 2.0]}
swing_height: 0.04
appearance: {preset: spider}
