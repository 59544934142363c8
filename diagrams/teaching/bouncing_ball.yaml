# A ball dropped from h0 bounces with restitution e: the velocity integrator resets to
# -e v when the height falls through zero (a zero-crossing event, located within the
# step). First impact at sqrt(2 h0 / g); each flight after lasts e^k 2 sqrt(2 h0 / g). The
# flights add up to sqrt(2 h0/g) (1 + 2e/(1 - e)) = 4.06 s: infinitely many bounces before
# that (Zeno), so the run stops at 3.9 s, after 14 of them.
name: bouncing_ball
description: A ball bouncing on the ground, with events.
params: {h0: 1.0, e: 0.8, g: 9.81}
blocks:
  gravity:  {type: sources.Constant, params: {k: "-${g}"}}
  velocity: {type: continuous.Integrator, params: {y_start: 0.0, reset: falling}}
  height:   {type: continuous.Integrator, params: {y_start: "${h0}", role: position}}
  rebound:  {type: math.Gain, params: {k: "-${e}"}}
connections:
  - gravity.y -> velocity.u
  - velocity.y -> height.u
  - height.y -> velocity.reset
  - velocity.y -> rebound.u
  - rebound.y -> velocity.x_reset
log: [height.y, velocity.y]
simulation: {duration: 3.9, step: 1.0e-3, solver: rk4, seed: 0}
