# dog_stand on a ramp: the ground rises along +x at `slope` rad; the body is asked to
# pitch with it (nose up is negative pitch about +y). It holds while tan(slope) < mu;
# above that the LP cannot find forces inside the friction pyramid and the dog slides.
name: dog_stand_ramp
extends: dog_stand.yaml
params:
  slope: 0.2618          # 15 degrees
  terrain: {kind: ramp, angle: "${slope}", x_start: -5.0, x_end: 5.0, z0: "-5.0*tan(${slope})"}
blocks:
  pitch_cmd: {type: sources.Constant, params: {k: "-${slope}"}}
  body: {params: {c_start: [0.0, 0.0, "${height}"], rpy_start: [0.0, "-${slope}", 0.0]}}
connections:
  - pitch_cmd.y -> controller.pitch_d
