# The dog of the paper standing (§3–6, Figure 2 without the gait controller): four feet
# planted on flat ground, the body controller holding height and a level attitude, the
# LP sharing the required wrench among the feet, the ground delivering it (eq. 9).
# At t = 2 s a sideways push (30 N for 0.2 s); at t = 5 s the heading command steps by
# 0.3 rad. Creature data are provisional (German Shepherd: 30 kg, 60 % on the fore legs).
name: dog_stand
params:
  mass: 30.0
  inertia: [[0.38, 0.0, 0.0], [0.0, 1.83, 0.0], [0.0, 0.0, 1.76]]
  height: 0.5
  terrain: {kind: flat}
  friction: {kind: uniform, mu: 0.8}
  feet_xy: [[0.24, 0.12], [0.24, -0.12], [-0.36, 0.12], [-0.36, -0.12]]   # LF, RF, LH, RH
blocks:
  v_cmd:      {type: sources.Constant, params: {k: [0.0, 0.0]}}
  yaw_cmd:    {type: sources.Step, params: {height: 0.3, start_time: 5.0}}
  height_cmd: {type: sources.Constant, params: {k: "${height}"}}
  push:       {type: sources.Pulse, params: {amplitude: 30.0, period: 100.0, width: 0.002, n_periods: 1, start_time: 2.0}}
  push_dir:   {type: math.Gain, params: {k: [0.0, 1.0, 0.0]}}
  feet:       {type: ground.PlantedFeet, params: {xy: "${feet_xy}", terrain: "${terrain}"}}
  controller: {type: control.BodyController, params: {mass: "${mass}", inertia: "${inertia}", period: 0.005}}
  terrain:    {type: ground.Terrain, params: {terrain: "${terrain}", friction: "${friction}"}}
  clearance:  {type: ground.BodyClearance, params: {terrain: "${terrain}"}}
  lp:         {type: forces.ForceDistributor, params: {mode: friction, period: 0.005}}
  contact:    {type: ground.Contact}
  body:       {type: body.RigidBody, params: {mass: "${mass}", inertia: "${inertia}", c_start: [0.0, 0.0, "${height}"]}}
connections:
  - v_cmd.y -> controller.v_d
  - yaw_cmd.y -> controller.yaw_d
  - height_cmd.y -> controller.height_d
  - body.c -> controller.c
  - body.c_dot -> controller.c_dot
  - body.rpy -> controller.rpy
  - body.omega -> controller.omega
  - clearance.ground_below -> controller.ground_height
  - feet.p_feet -> terrain.p_feet
  - body.c -> clearance.c
  - body.R -> clearance.R
  - controller.F_r -> lp.F_r
  - controller.T_r -> lp.T_r
  - feet.p_feet -> lp.p_feet
  - body.c -> lp.c
  - feet.contact -> lp.contact
  - terrain.mu -> lp.mu
  - terrain.normal -> lp.normal
  - lp.f_cmd -> contact.f_cmd
  - terrain.normal -> contact.normal
  - terrain.mu -> contact.mu
  - feet.contact -> contact.contact
  - contact.f_feet -> body.f_feet
  - feet.p_feet -> body.p_feet
  - push.y -> push_dir.u
  - push_dir.y -> body.f_ext
log: [body.c, body.c_dot, body.rpy, contact.f_feet, contact.slip, lp.residual, lp.status, lp.solve_time,
      clearance.clearance, push_dir.y, yaw_cmd.y]
simulation: {duration: 8.0, step: 1.0e-3, solver: rk4, seed: 0, log_every: 5}
