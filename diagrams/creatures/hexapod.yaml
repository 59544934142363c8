# A six-legged walker: the same blocks as the dog, a different file. Legs front to back
# on each side (L1 R1 L2 R2 L3 R3); three segments each. Gaits: the wave gait (one leg
# up at a time, back to front on each side) and the tripod gait (L1, R2, L3 against
# R1, L2, R3). Drawn as a grey robot (appearance: the robot preset).
name: hexapod
body:
  mass: 6.0
  inertia: [0.03, 0.09, 0.11]
  size: [0.50, 0.18, 0.08]
  height: 0.20
legs:
  - {name: L1, hip: [0.20, 0.09, 0.0], segments: [0.10, 0.18, 0.08], bend: forward, reach: {forward: 0.12, backward: 0.12, lateral: 0.10}, stance_offset: [0.04, 0.14]}
  - {name: R1, hip: [0.20, -0.09, 0.0], segments: [0.10, 0.18, 0.08], bend: forward, reach: {forward: 0.12, backward: 0.12, lateral: 0.10}, stance_offset: [0.04, -0.14]}
  - {name: L2, hip: [0.0, 0.09, 0.0], segments: [0.10, 0.18, 0.08], bend: forward, reach: {forward: 0.12, backward: 0.12, lateral: 0.10}, stance_offset: [0.0, 0.16]}
  - {name: R2, hip: [0.0, -0.09, 0.0], segments: [0.10, 0.18, 0.08], bend: forward, reach: {forward: 0.12, backward: 0.12, lateral: 0.10}, stance_offset: [0.0, -0.16]}
  - {name: L3, hip: [-0.20, 0.09, 0.0], segments: [0.10, 0.18, 0.08], bend: forward, reach: {forward: 0.12, backward: 0.12, lateral: 0.10}, stance_offset: [-0.04, 0.14]}
  - {name: R3, hip: [-0.20, -0.09, 0.0], segments: [0.10, 0.18, 0.08], bend: forward, reach: {forward: 0.12, backward: 0.12, lateral: 0.10}, stance_offset: [-0.04, -0.14]}
head: {neck_base: [0.25, 0.0, 0.02], neck_length: 0.05, head_length: 0.08, neck_pitch: 0.0}
tail: {base: [-0.25, 0.0, 0.0], length: 0.0, pitch: 0.0}
gaits:
  wave: {duty: 0.83, phase: {L3: 0.0, L2: 0.1667, L1: 0.3333, R3: 0.5, R2: 0.6667, R1: 0.8333}, speed: [0.0, 0.12], frequency: [0.8, 2.0]}
  tripod: {duty: 0.5, phase: {L1: 0.0, R2: 0.0, L3: 0.0, R1: 0.5, L2: 0.5, R3: 0.5}, speed: [0.08, 1.0], frequency: [1.2, 2.0]}
swing_height: 0.05
appearance: {preset: robot}
