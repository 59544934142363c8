# A horse: about 500 kg, legs 1.5 m from shoulder and hip joints to the hoof, a barrel
# 1.65 m long (`gaitflow new-creature --legs 4 --mass 500 --leg-length 1.5 --like horse`: the
# dog's body plan scaled by geometric similarity, its gait table by Froude scaling;
# docs/creature-format.md), the long neck raised, the head 0.6 m. Front legs two segments,
# hind legs three (the hock: the paper's Figure 1). Gaits: the four-beat walk (LF -> RH -> RF
# -> LH) and the trot (diagonal pairs). Drawn as a bay: brown with a black mane, tail and
# lower legs (appearance: the horse preset).
name: horse
body:
  mass: 500.0
  inertia: [39.98, 136.9, 130.0]
  size: [1.65, 0.63, 0.75]
  height: 1.40
legs:
  - name: LF
    hip: [0.4949, 0.2143, -0.119]
    segments: [0.7381, 0.7619]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.62, backward: 0.62, lateral: 0.14}
    stance_offset: [0.07143, 0.0]
  - name: RF
    hip: [0.4949, -0.2143, -0.119]
    segments: [0.7381, 0.7619]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.62, backward: 0.62, lateral: 0.14}
    stance_offset: [0.07143, 0.0]
  - name: LH
    hip: [-0.7424, 0.2143, -0.119]
    segments: [0.5714, 0.5714, 0.3571]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.8, 1.8]}
    reach: {forward: 0.62, backward: 0.62, lateral: 0.14}
    stance_offset: [0.0, 0.09524]
  - name: RH
    hip: [-0.7424, -0.2143, -0.119]
    segments: [0.5714, 0.5714, 0.3571]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.8, 1.8]}
    reach: {forward: 0.62, backward: 0.62, lateral: 0.14}
    stance_offset: [0.0, -0.09524]
head: {neck_base: [0.70, 0.0, 0.22], neck_length: 0.85, head_length: 0.60, neck_pitch: 0.85}
tail: {base: [-0.84, 0.0, 0.26], length: 0.95, pitch: -0.3}
gaits:
  walk: {duty: 0.75, phase: {LF: 0.0, RH: 0.25, RF: 0.5, LH: 0.75}, speed: [0.0, 1.929], frequency: [0.45, 0.42]}
  trot: {duty: 0.5, phase: {LF: 0.0, RH: 0.0, RF: 0.5, LH: 0.5}, speed: [1.62, 5.0], frequency: [0.9, 0.27]}
swing_height: 0.1905
appearance: {preset: horse}
