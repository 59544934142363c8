# A domestic cat: about 4 kg, legs 0.28 m (shoulder height about 0.25 m), a body 0.41 m long
# (`gaitflow new-creature --legs 4 --mass 4 --leg-length 0.28 --like cat`: the dog's body plan
# scaled by geometric similarity, its gait table by Froude scaling; docs/creature-format.md).
# Front legs two segments, hind legs three (the paper's Figure 1); the tail, about 0.7 of the
# body's length, is held up. Gaits: the walk (three feet down, LF -> RH -> RF -> LH) and the
# trot (diagonal pairs), as cats use them. Drawn as an orange tabby (appearance: the cat preset).
name: cat
body:
  mass: 4.0
  inertia: [0.008363, 0.05913, 0.05913]
  size: [0.42, 0.13, 0.14]
  height: 0.24
legs:
  - name: LF
    hip: [0.1218, 0.04, -0.02222]
    segments: [0.1378, 0.1422]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.145, backward: 0.145, lateral: 0.04}
    stance_offset: [0.01333, 0.0]
  - name: RF
    hip: [0.1218, -0.04, -0.02222]
    segments: [0.1378, 0.1422]
    bend: back
    joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
    reach: {forward: 0.145, backward: 0.145, lateral: 0.04}
    stance_offset: [0.01333, 0.0]
  - name: LH
    hip: [-0.1827, 0.04, -0.02222]
    segments: [0.1067, 0.1067, 0.06667]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.8, 1.8]}
    reach: {forward: 0.145, backward: 0.145, lateral: 0.04}
    stance_offset: [0.0, 0.01778]
  - name: RH
    hip: [-0.1827, -0.04, -0.02222]
    segments: [0.1067, 0.1067, 0.06667]
    bend: forward
    joint_limits: {hip_pitch: [-1.3, 1.3], hip_roll: [-0.6, 0.6], knee: [-2.6, 0.0], paw: [-1.8, 1.8]}
    reach: {forward: 0.145, backward: 0.145, lateral: 0.04}
    stance_offset: [0.0, -0.01778]
head: {neck_base: [0.16, 0.0, 0.04], neck_length: 0.06, head_length: 0.11, neck_pitch: 0.9}
tail: {base: [-0.20, 0.0, 0.04], length: 0.28, pitch: 0.6}
gaits:
  walk: {duty: 0.75, phase: {LF: 0.0, RH: 0.25, RF: 0.5, LH: 0.75}, speed: [0.0, 0.8333], frequency: [0.8, 1.8]}
  trot: {duty: 0.5, phase: {LF: 0.0, RH: 0.0, RF: 0.5, LH: 0.5}, speed: [0.7, 2.4], frequency: [2.0, 1.012]}
swing_height: 0.03556
appearance: {preset: cat}
