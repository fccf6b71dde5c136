<!-- Ant for mctspo (MuJoCo 2.2): Roboschool's ant.xml as Bullet's MJCF importer built
     it. The rules are those of the upstream importer (bullet3's BulletMJCFImporter); the
     Bullet fork Roboschool was built against could not be read.
     - Geometry and joint ranges are Roboschool's: gym's ant with hips -40..40 degrees and
       ankles 30..100 (legs 1 and 4) or -100..-30 (legs 2 and 3). Roboschool's XML has
       its free joint commented out: in Bullet a top-level body without joints becomes a
       floating base, in MuJoCo it would be welded to the world, so a free joint is added.
     - Mass, centre of mass and inertia: Bullet's own, from pybullet 3.2.7
       (getDynamicsInfo of pybullet_envs' robot, tools/bullet-reference/,
       tests/data/bullet/links.csv), as an explicit <inertial> in every body, six
       digits; inertiafromgeom="false", so MuJoCo computes nothing from the geoms.
       Bullet's rule behind them: 1000 kg/m^3 x geom volume; inertia of the geoms'
       bounding box padded by the 0.04 m collision margin; centre of mass at the middle
       of the body's last geom if it is a fromto, else at the body origin.
     - Limits (solreflimit "0 -242.424", solimplimit "0.99 0.99 0.001"): stiffness 0,
       outward velocity removed within a substep. A joint the reset puts beyond its
       limit stays there and only cannot go further out, as in Bullet (which pushes back
       only overshoots under 0.04 rad; MuJoCo's default limit is a spring).
       Roboschool's XML says density 5, which the importer does not read. Torso 65.4 kg,
       each upper leg piece 7.8 kg, each lower leg 13.5 kg: about 182 kg in all, against
       0.91 kg for gym's ant. The leg inertias are diagonal in the world's axes (Bullet's
       bounding box), not along the legs.
     - Ankles: Roboschool's axes (-1 1 0, 1 1 0) have length sqrt 2; Bullet uses them as
       written, which doubles the joint's mass-matrix entry and halves its response to
       its torque. MuJoCo normalises axes, so the ankle motors have half the gear (125
       instead of 250): the same response to the motor in any pose (docs/robots.md).
     - The importer ignores joint armature, damping and stiffness: none here.
     - Friction (a choice): Bullet multiplies the two bodies' frictions; Roboschool's ant
       geoms say 1.5 and its ground plane 0.8, so robot geoms and floor carry
       1.5 x 0.8 = 1.2 (MuJoCo takes the larger of the two, which is then 1.2).
     - Kept from Roboschool's XML for MuJoCo's own contact model (Bullet does not read
       them): condim 3, margin 0.01, and conaffinity 0 on the robot (no self-collision;
       only the floor collides with it).
     - Driven as Roboschool's (power 2.5 x power_coef 100 = 250 N m per joint), timestep
       0.0165/4 s, gravity 9.8, Euler. Actuators in Roboschool's joint order:
       hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3, hip_4, ankle_4. -->
<mujoco model="ant">
  <compiler angle="degree" inertiafromgeom="false"/>
  <option timestep="0.004125" gravity="0 0 -9.8" integrator="Euler"/>
  <size njmax="150" nconmax="40"/>
  <default>
    <joint armature="0" damping="0" stiffness="0" limited="true"
           solreflimit="0 -242.424" solimplimit="0.99 0.99 0.001"/>
    <geom conaffinity="0" condim="3" friction="1.2 0.1 0.1" margin="0.01"
          rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light directional="true" pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1" condim="3"
          friction="1.2 0.1 0.1" rgba="0.8 0.9 0.8 1"/>
    <site name="target" type="sphere" pos="3 0 0" size="1" rgba="0.2 0.8 0.2 0.2"/>
    <body name="torso" pos="0 0 0.75">
      <inertial pos="0 0 0" mass="65.4498" diaginertia="1.63625 1.63625 1.63625"/>
      <joint name="root" type="free" pos="0 0 0" limited="false" margin="0.01"/>
      <geom name="torso_geom" type="sphere" pos="0 0 0" size="0.25"/>
      <body name="front_left_leg" pos="0 0 0">
        <inertial pos="0.1 0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
        <geom name="aux_1_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
        <body name="aux_1" pos="0.2 0.2 0">
          <inertial pos="0.1 0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
          <joint name="hip_1" type="hinge" axis="0 0 1" pos="0 0 0" range="-40 40"/>
          <geom name="left_leg_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
          <body name="front_left_foot" pos="0.2 0.2 0">
            <inertial pos="0.2 0.2 0" mass="13.5184" diaginertia="0.526318 0.526318 0.922859"/>
            <joint name="ankle_1" type="hinge" axis="-1 1 0" pos="0 0 0" range="30 100"/>
            <geom name="left_ankle_geom" type="capsule" fromto="0 0 0 0.4 0.4 0" size="0.08"/>
          </body>
        </body>
      </body>
      <body name="front_right_leg" pos="0 0 0">
        <inertial pos="-0.1 0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
        <geom name="aux_2_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
        <body name="aux_2" pos="-0.2 0.2 0">
          <inertial pos="-0.1 0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
          <joint name="hip_2" type="hinge" axis="0 0 1" pos="0 0 0" range="-40 40"/>
          <geom name="right_leg_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
          <body name="front_right_foot" pos="-0.2 0.2 0">
            <inertial pos="-0.2 0.2 0" mass="13.5184" diaginertia="0.526318 0.526318 0.922859"/>
            <joint name="ankle_2" type="hinge" axis="1 1 0" pos="0 0 0" range="-100 -30"/>
            <geom name="right_ankle_geom" type="capsule" fromto="0 0 0 -0.4 0.4 0" size="0.08"/>
          </body>
        </body>
      </body>
      <body name="left_back_leg" pos="0 0 0">
        <inertial pos="-0.1 -0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
        <geom name="aux_3_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
        <body name="aux_3" pos="-0.2 -0.2 0">
          <inertial pos="-0.1 -0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
          <joint name="hip_3" type="hinge" axis="0 0 1" pos="0 0 0" range="-40 40"/>
          <geom name="back_leg_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
          <body name="left_back_foot" pos="-0.2 -0.2 0">
            <inertial pos="-0.2 -0.2 0" mass="13.5184" diaginertia="0.526318 0.526318 0.922859"/>
            <joint name="ankle_3" type="hinge" axis="-1 1 0" pos="0 0 0" range="-100 -30"/>
            <geom name="third_ankle_geom" type="capsule" fromto="0 0 0 -0.4 -0.4 0" size="0.08"/>
          </body>
        </body>
      </body>
      <body name="right_back_leg" pos="0 0 0">
        <inertial pos="0.1 -0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
        <geom name="aux_4_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
        <body name="aux_4" pos="0.2 -0.2 0">
          <inertial pos="0.1 -0.1 0" mass="7.83155" diaginertia="0.16394 0.16394 0.252698"/>
          <joint name="hip_4" type="hinge" axis="0 0 1" pos="0 0 0" range="-40 40"/>
          <geom name="rightback_leg_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
          <body name="right_back_foot" pos="0.2 -0.2 0">
            <inertial pos="0.2 -0.2 0" mass="13.5184" diaginertia="0.526318 0.526318 0.922859"/>
            <joint name="ankle_4" type="hinge" axis="1 1 0" pos="0 0 0" range="30 100"/>
            <geom name="fourth_ankle_geom" type="capsule" fromto="0 0 0 0.4 -0.4 0" size="0.08"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="hip_1" joint="hip_1" gear="250"/>
    <motor name="ankle_1" joint="ankle_1" gear="125"/>
    <motor name="hip_2" joint="hip_2" gear="250"/>
    <motor name="ankle_2" joint="ankle_2" gear="125"/>
    <motor name="hip_3" joint="hip_3" gear="250"/>
    <motor name="ankle_3" joint="ankle_3" gear="125"/>
    <motor name="hip_4" joint="hip_4" gear="250"/>
    <motor name="ankle_4" joint="ankle_4" gear="125"/>
  </actuator>
</mujoco>
