# The chase of the paper's §8: "a little red ball was the target our dog was trying to
# catch. With simulated visual sensors, we compute the position of the ball. The motion
# driving system commands the dog to head towards the ball and to move towards it with a
# velocity proportional to the distance from the ball." The head looks at the ball; when
# the dog comes close, the ball rolls away to a new place. 60 s on flat ground.
name: dog_pursuit
extends: dog_walk.yaml
remove: [command]
blocks:
  ball:    {type: world.Ball, params: {terrain: "${terrain}", start: [6.0, 3.0], radius: 0.1,
                                       catch_radius: "0.8 * ${creature.leg_length} / 0.63"}}
  vision:  {type: vision.GeometricVision, params: {terrain: "${terrain}", target_radius: 0.1}}
  # speeds Froude-scaled from the dog's (${froude}, dog_walk.yaml); accelerations go as g
  planner: {type: planning.Pursuit, params: {max_speed: "2.5 * ${froude}", search_speed: "0.3 * ${froude}",
                                             gain: "0.7 / ${froude}"}}
connections:
  - body.c -> ball.dog
  - head.head_position -> vision.head_position
  - head.gaze -> vision.gaze
  - ball.position -> vision.target
  - vision.visible -> planner.visible
  - vision.estimate -> planner.estimate
  - body.c -> planner.c
  - body.rpy -> planner.rpy
  - planner.v_d -> gait.v_d
  - planner.yaw_d -> controller.yaw_d
  - planner.a_d -> controller.a_d
  - planner.yaw_rate_d -> controller.yaw_rate_d
  - planner.look -> head.look
  - planner.look_at -> head.target
log: [ball.position, ball.catches, vision.visible, vision.bearing, vision.distance, planner.v_d, planner.yaw_d,
      head.head_position,
      planner.speed, planner.searching]
metrics:
  - locomotion: {command: planner}
  - pursuit: {ball: ball, planner: planner}
simulation: {duration: 60.0}
