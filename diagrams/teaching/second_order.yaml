# A closed position loop from generic blocks only (docs/design.md §3): the double-integral
# ideal controller a = w^2 (s_d - s) - 2 u w s_dot around two integrators. Its step
# response is s/s_d = 1 / (s^2/w^2 + 2u s/w + 1): 4.33 % overshoot, peak at 1.415 s.
name: second_order
description: Ideal double-integral-plant controller and its plant, from generic blocks.
params: {u: 0.707, w: 3.14}
blocks:
  setpoint: {type: sources.Step, params: {height: 1.0, start_time: 0.0}}
  error:    {type: math.Sum, params: {signs: "+-"}}
  kp:       {type: math.Gain, params: {k: "${w}**2"}}
  kd:       {type: math.Gain, params: {k: "2*${u}*${w}"}}
  accel:    {type: math.Sum, params: {signs: "+-"}}
  velocity: {type: continuous.Integrator, params: {y_start: 0.0}}
  position: {type: continuous.Integrator, params: {y_start: 0.0, role: position}}
connections:
  - setpoint.y -> error.u1
  - position.y -> error.u2
  - error.y -> kp.u
  - kp.y -> accel.u1
  - velocity.y -> kd.u
  - kd.y -> accel.u2
  - accel.y -> velocity.u
  - velocity.y -> position.u
log: [position.y, setpoint.y, velocity.y]
metrics:
  - step_response: {signal: position.y, target: 1.0}
simulation: {duration: 10.0, step: 1.0e-3, solver: rk4, seed: 0}
