# A biped: about 60 kg, legs 0.9 m long (thigh, shank, foot), an upright torso with the
# c.o.g. 1.0 m above the ground and the hips 0.18 m below it, 0.2 m apart. Point feet: in
# single support the body is an inverted pendulum over one foot, so it walks only with the
# gait controller's balance option (docs/creature-format.md, "Line and point support").
# Walk: duty 0.6 (two double-support phases of 10 % of the stride), the legs half a
# stride apart, a human's stride frequency.
name: biped
body:
  mass: 60.0
  inertia: [3.2, 2.9, 0.9]
  size: [0.25, 0.36, 0.70]
  height: 1.0
legs:
  - name: L
    hip: [0.0, 0.10, -0.18]
    segments: [0.42, 0.40, 0.08]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.2, 1.2]}
    reach: {forward: 0.32, backward: 0.32, lateral: 0.14}
    stance_offset: [0.0, 0.0]
  - name: R
    hip: [0.0, -0.10, -0.18]
    segments: [0.42, 0.40, 0.08]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.2, 1.2]}
    reach: {forward: 0.32, backward: 0.32, lateral: 0.14}
    stance_offset: [0.0, 0.0]
head: {neck_base: [0.0, 0.0, 0.35], neck_length: 0.08, head_length: 0.14, neck_pitch: 1.5, ears: false}
gaits:
  walk: {duty: 0.6, phase: {L: 0.0, R: 0.5}, speed: [0.0, 1.0], frequency: [1.0, 0.3]}
swing_height: 0.08
appearance: {preset: biped}
