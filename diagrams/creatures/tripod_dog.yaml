# A three-legged dog: the German Shepherd of dog.yaml without its right hind leg. The
# remaining hind leg has moved under the midline and forward (its foot 0.16 m ahead of
# the hip, as tripawds stand), the fore feet a little back, so the c.o.g. sits over the
# triangle of the three feet. Whenever one leg is up the support is a line, so it walks
# only with the gait controller's balance option (docs/creature-format.md, "Line and
# point support"): the weight shifts over the two feet left before each lift-off.
name: tripod_dog
body:
  mass: 28.0
  inertia: [0.36, 1.71, 1.64]
  size: [0.80, 0.24, 0.26]
  height: 0.50
legs:
  - name: LF
    hip: [0.24, 0.09, -0.05]
    segments: [0.31, 0.32]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.30, backward: 0.30, lateral: 0.14}
    stance_offset: [-0.04, 0.0]
  - name: RF
    hip: [0.24, -0.09, -0.05]
    segments: [0.31, 0.32]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.30, backward: 0.30, lateral: 0.14}
    stance_offset: [-0.04, 0.0]
  - name: H
    hip: [-0.36, 0.0, -0.05]
    segments: [0.24, 0.24, 0.15]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.8, 1.8]}
    reach: {forward: 0.24, backward: 0.24, lateral: 0.12}
    stance_offset: [0.16, 0.0]
head: {neck_base: [0.34, 0.0, 0.08], neck_length: 0.24, head_length: 0.25, neck_pitch: 0.7}
tail: {base: [-0.42, 0.0, 0.06], length: 0.40, pitch: -0.6}
gaits:
  # one leg up at a time, LF -> RF -> H, in short frequent steps (1.98 Hz by the clock at 0.6 m/s, 1.8 with its waits; a
  # 0.08 s swing): the lines of two feet, over which the body is a pendulum, are short
  walk: {duty: 0.85, phase: {LF: 0.0, RF: 0.333, H: 0.667}, speed: [0.0, 1.0], frequency: [1.5, 0.8]}
swing_height: 0.07
appearance: {preset: dog}
