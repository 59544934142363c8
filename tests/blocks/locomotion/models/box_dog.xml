<!-- The same quadruped as box_dog.urdf in MJCF, but its trunk a box geom of density 1000
     (0.6 x 0.2 x 0.1 m: 12 kg, MuJoCo computes its inertia) and a free ball beside it. -->
<mujoco model="box_dog">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="trunk" pos="0 0 0.7">
      <freejoint name="root"/>
      <geom name="torso" type="box" size="0.3 0.1 0.05" density="1000" pos="0.02 0 0.01"/>
      <body name="front_left_thigh" pos="0.3 0.1 0">
        <joint name="front_left_roll" type="hinge" axis="1 0 0"/>
        <joint name="front_left_pitch" type="hinge" axis="0 1 0"/>
        <inertial pos="-0.025 0 -0.15" mass="1" diaginertia="0.01 0.01 0.001"/>
        <body name="front_left_shin" pos="-0.05 0 -0.3">
          <joint name="front_left_knee" type="hinge" axis="0 1 0"/>
          <inertial pos="0.025 0 -0.15" mass="0.5" diaginertia="0.004 0.004 0.0005"/>
          <body name="front_left_foot" pos="0.05 0 -0.3">
            <inertial pos="0 0 0" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
            <geom type="sphere" size="0.02" mass="0"/>
          </body>
        </body>
      </body>
      <body name="front_right_thigh" pos="0.3 -0.1 0">
        <joint name="front_right_roll" type="hinge" axis="1 0 0"/>
        <joint name="front_right_pitch" type="hinge" axis="0 1 0"/>
        <inertial pos="-0.025 0 -0.15" mass="1" diaginertia="0.01 0.01 0.001"/>
        <body name="front_right_shin" pos="-0.05 0 -0.3">
          <joint name="front_right_knee" type="hinge" axis="0 1 0"/>
          <inertial pos="0.025 0 -0.15" mass="0.5" diaginertia="0.004 0.004 0.0005"/>
          <body name="front_right_foot" pos="0.05 0 -0.3">
            <inertial pos="0 0 0" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
            <geom type="sphere" size="0.02" mass="0"/>
          </body>
        </body>
      </body>
      <body name="back_left_thigh" pos="-0.3 0.1 0">
        <joint name="back_left_roll" type="hinge" axis="1 0 0"/>
        <joint name="back_left_pitch" type="hinge" axis="0 1 0"/>
        <inertial pos="0.025 0 -0.15" mass="1" diaginertia="0.01 0.01 0.001"/>
        <body name="back_left_shin" pos="0.05 0 -0.3">
          <joint name="back_left_knee" type="hinge" axis="0 1 0"/>
          <inertial pos="-0.025 0 -0.15" mass="0.5" diaginertia="0.004 0.004 0.0005"/>
          <body name="back_left_foot" pos="-0.05 0 -0.3">
            <inertial pos="0 0 0" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
            <geom type="sphere" size="0.02" mass="0"/>
          </body>
        </body>
      </body>
      <body name="back_right_thigh" pos="-0.3 -0.1 0">
        <joint name="back_right_roll" type="hinge" axis="1 0 0"/>
        <joint name="back_right_pitch" type="hinge" axis="0 1 0"/>
        <inertial pos="0.025 0 -0.15" mass="1" diaginertia="0.01 0.01 0.001"/>
        <body name="back_right_shin" pos="0.05 0 -0.3">
          <joint name="back_right_knee" type="hinge" axis="0 1 0"/>
          <inertial pos="-0.025 0 -0.15" mass="0.5" diaginertia="0.004 0.004 0.0005"/>
          <body name="back_right_foot" pos="-0.05 0 -0.3">
            <inertial pos="0 0 0" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
            <geom type="sphere" size="0.02" mass="0"/>
          </body>
        </body>
      </body>
    </body>
    <body name="ball" pos="1 0 0.1">
      <freejoint/>
      <geom type="sphere" size="0.1" density="500"/>
    </body>
  </worldbody>
</mujoco>
