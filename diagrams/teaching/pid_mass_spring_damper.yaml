# A PID loop on a mass-spring-damper: m x'' + c x' + k x = F, F from a PID with a filtered
# derivative. Lesson 2: tune it, draw its Bode plot and margins, its root locus over Kp.
#   gaitflow analyze pid_mass_spring_damper --loop pid.u_m --gain pid.Kp --range 0.5:40
name: pid_mass_spring_damper
description: PID position control of a mass on a spring with a damper.
params: {m: 1.0, c: 0.5, k: 2.0}
blocks:
  setpoint: {type: sources.Step, params: {height: 1.0, start_time: 0.0}}
  pid:      {type: continuous.PID, params: {Kp: 8.0, Ki: 4.0, Kd: 1.5, N: 50.0}}
  plant:    {type: continuous.TransferFunction, params: {b: [1.0], a: ["${m}", "${c}", "${k}"]}}
connections:
  - setpoint.y -> pid.u_s
  - plant.y -> pid.u_m
  - pid.y -> plant.u
log: [plant.y, pid.y, setpoint.y]
metrics:
  - step_response: {signal: plant.y, target: 1.0}
simulation: {duration: 10.0, step: 1.0e-3, solver: rk4, seed: 0}
