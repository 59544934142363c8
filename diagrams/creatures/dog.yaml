# A German Shepherd (docs/design.md §5a): about 30 kg, hip height about 0.55 m, shoulder to hip
# about 0.6 m, 60 % of the weight on the fore legs (the c.o.g. sits 0.24 m behind the
# shoulders and 0.36 m ahead of the hips; the fore feet stand 3 cm ahead of the shoulders,
# which puts 57 % of the weight on them, and the hind feet 4 cm wide of the hips). Front legs have two segments, hind legs three
# (the paper's Figure 1), 0.63 m long with the hips 0.45 m high: long enough that every corner of
# the reach box is reached (the creature checker; docs/creature-format.md). Gaits: walk and trot
# with the walk-to-trot band measured in dogs. Drawn tan with a black saddle (appearance: the dog preset).
name: german_shepherd
body:
  mass: 30.0
  inertia: [0.38, 1.83, 1.76]
  size: [0.80, 0.24, 0.26]
  height: 0.50
legs:
  - name: LF
    hip: [0.24, 0.09, -0.05]
    segments: [0.31, 0.32]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.36, backward: 0.36, lateral: 0.16}
    stance_offset: [0.03, 0.0]
  - name: RF
    hip: [0.24, -0.09, -0.05]
    segments: [0.31, 0.32]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.36, backward: 0.36, lateral: 0.16}
    stance_offset: [0.03, 0.0]
  - name: LH
    hip: [-0.36, 0.09, -0.05]
    segments: [0.24, 0.24, 0.15]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.8, 1.8]}
    reach: {forward: 0.36, backward: 0.36, lateral: 0.16}
    stance_offset: [0.0, 0.04]
  - name: RH
    hip: [-0.36, -0.09, -0.05]
    segments: [0.24, 0.24, 0.15]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.8, 1.8]}
    reach: {forward: 0.36, backward: 0.36, lateral: 0.16}
    stance_offset: [0.0, -0.04]
head: {neck_base: [0.34, 0.0, 0.08], neck_length: 0.24, head_length: 0.25, neck_pitch: 0.7}
tail: {base: [-0.42, 0.0, 0.06], length: 0.40, pitch: -0.6}
gaits:
  # lift order LF -> RH -> RF -> LH (the paper, §7), three feet down at a time
  walk: {duty: 0.75, phase: {LF: 0.0, RH: 0.25, RF: 0.5, LH: 0.75}, speed: [0.0, 1.25], frequency: [0.5, 0.75]}
  # diagonal pairs together, two feet down
  trot: {duty: 0.5, phase: {LF: 0.0, RH: 0.0, RF: 0.5, LH: 0.5}, speed: [1.05, 4.0], frequency: [1.3, 0.45]}
swing_height: 0.08
appearance: {preset: dog}
