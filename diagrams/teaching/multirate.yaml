# The same position loop as second_order.yaml, but the controller is sampled: position
# and velocity are read at 10 Hz (zero-order holds), the control is computed from the
# held samples and held until the next sample, while the plant integrates at 1 kHz.
# The held velocity lags, so the loop is less damped: the peak comes at 1.25 s instead
# of 1.415 s and the overshoot grows to 4.4 % (try --set period=0.2: 1.06 s, 4.7 %).
name: multirate
extends: second_order.yaml
params: {period: 0.1}
blocks:
  sample_position: {type: discrete.ZeroOrderHold, params: {period: "${period}"}}
  sample_velocity: {type: discrete.ZeroOrderHold, params: {period: "${period}"}}
connections:
  - position.y -> sample_position.u
  - velocity.y -> sample_velocity.u
  - sample_position.y -> error.u2
  - sample_velocity.y -> kd.u
log: [sample_position.y]
