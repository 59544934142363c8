# A room heated by a thermostat: tau T' = T_out - T + K heater, the heater switched by a
# relay with hysteresis on the error T_set - T (on at +band, off at -band). The relay
# switches at the exact crossing times (zero-crossing events, period: 0).
name: thermostat
description: On-off temperature control with hysteresis, with events.
params: {T_set: 20.0, band: 0.5, T_out: 10.0, K: 15.0, tau: 20.0, T0: 15.0}
blocks:
  setpoint: {type: sources.Constant, params: {k: "${T_set}"}}
  outside:  {type: sources.Constant, params: {k: "${T_out}"}}
  error:    {type: math.Sum, params: {signs: "+-"}}
  relay:    {type: nonlinear.Relay, params: {u_on: "${band}", u_off: "-${band}", on_value: "${K}", off_value: 0.0,
                                             start_on: true, period: 0}}
  room:     {type: continuous.FirstOrder, params: {k: 1.0, T: "${tau}", y_start: "${T0}"}}
  load:     {type: math.Sum, params: {signs: "++"}}
connections:
  - setpoint.y -> error.u1
  - room.y -> error.u2
  - error.y -> relay.u
  - outside.y -> load.u1
  - relay.y -> load.u2
  - load.y -> room.u
log: [room.y, relay.y]
simulation: {duration: 120.0, step: 1.0e-2, solver: rk4, seed: 0}
