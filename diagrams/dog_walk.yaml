# The dog of the paper walking at 0.6 m/s on flat ground: Figure 2 whole. The motion
# command gives velocity and heading; the body controller (§4) the required wrench; the
# LP (§5) shares it among the feet the gait controller (§7) has down; the ground (§6)
# delivers it; the rigid body moves. The other locomotion diagrams extend this one.
name: dog_walk
creature: creatures/dog.yaml
params:
  terrain: {kind: flat}
  friction: {kind: uniform, mu: 0.8}
  # Froude scaling (docs/creature-format.md): times go as sqrt(L / g), speeds as sqrt(g L);
  # the timings and speeds below were tuned on the dog, whose legs are 0.63 m long
  froude: "sqrt(${creature.leg_length} / 0.63)"
blocks:
  command:    {type: gait.MotionCommand, params: {speed: [[0.0, "0.6 * ${froude}"]], heading: [[0.0, 0.0]], period: 0.005}}
  height_cmd: {type: sources.Constant, params: {k: "${creature.body.height}"}}
  gait:       {type: gait.GaitController, params: {creature: "${creature}", terrain: "${terrain}", period: 0.005,
                                                 k_velocity: "0.08 * ${froude}", jam_recovery_time: "0.15 * ${froude}",
                                                 slide_speed: "0.6 * ${froude}"}}
  controller: {type: control.BodyController, params: {mass: "${creature.body.mass}", inertia: "${creature.body.inertia}", period: 0.005}}
  terrain:    {type: ground.Terrain, params: {terrain: "${terrain}", friction: "${friction}"}}
  clearance:  {type: ground.BodyClearance, params: {terrain: "${terrain}", body_half_size: "0.5*array(${creature.body.size})", period: 0.005}}
  lp:         {type: forces.ForceDistributor, params: {mode: friction, period: 0.005, weights: [1, 1, 1, 5, 5, 5],
                                                     f_max: "${creature.max_foot_force}"}}
  contact:    {type: ground.Contact}
  legs:       {type: gait.LegKinematics, params: {creature: "${creature}", period: 0.02}}
  head:       {type: gait.HeadNeckTail, params: {creature: "${creature}", period: 0.01}}
  body:       {type: body.RigidBody, params: {mass: "${creature.body.mass}", inertia: "${creature.body.inertia}", c_start: [0.0, 0.0, "${creature.body.height}"]}}
connections:
  - gait.v_body_d -> controller.v_d
  - command.a_d -> controller.a_d
  - command.yaw_rate_d -> controller.yaw_rate_d
  - command.yaw_d -> controller.yaw_d
  - height_cmd.y -> controller.height_d
  - body.c -> controller.c
  - body.c_dot -> controller.c_dot
  - body.rpy -> controller.rpy
  - body.omega -> controller.omega
  - clearance.ground_below -> controller.ground_height
  - clearance.ground_pitch -> controller.pitch_d
  - body.c -> gait.c
  - body.c_dot -> gait.c_dot
  - body.rpy -> gait.rpy
  - body.omega -> gait.omega
  - command.v_d -> gait.v_d
  - contact.slip -> gait.slip
  - lp.f_cmd -> gait.f_cmd
  - gait.p_feet -> terrain.p_feet
  - body.c -> clearance.c
  - body.R -> clearance.R
  - controller.F_r -> lp.F_r
  - controller.T_r -> lp.T_r
  - gait.p_feet -> lp.p_feet
  - body.c -> lp.c
  - gait.contact -> lp.contact
  - terrain.mu -> lp.mu
  - terrain.normal -> lp.normal
  - lp.f_cmd -> contact.f_cmd
  - terrain.normal -> contact.normal
  - terrain.mu -> contact.mu
  - gait.contact -> contact.contact
  - contact.f_feet -> body.f_feet
  - gait.p_feet -> body.p_feet
  - gait.p_feet -> legs.p_feet
  - body.c -> legs.c
  - body.R -> legs.R
  - body.c -> head.c
  - body.R -> head.R
log: [body.c, body.c_dot, body.rpy, body.omega, gait.contact, gait.p_feet, gait.leg_state, gait.leg_phase, gait.gait,
      gait.stride_frequency, gait.jams, contact.f_feet, contact.slip, lp.residual, lp.status, clearance.clearance,
      command.v_d, command.yaw_d, legs.joints, legs.points, legs.reach_error, head.angles, head.points, head.gaze]
metrics: [locomotion]
simulation: {duration: 10.0, step: 5.0e-3, solver: rk4, seed: 0, log_every: 1}
