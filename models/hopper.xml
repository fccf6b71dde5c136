<!-- Hopper for mctspo (MuJoCo 2.2): Roboschool's hopper.xml as Bullet's MJCF importer
     built it. The rules are those of the upstream importer (bullet3's
     BulletMJCFImporter); the Bullet fork Roboschool was built against could not be read.
     - Geometry, joints and ranges are Roboschool's: its XML has global coordinates with
       every body pos deleted, so here every body sits at the origin and joints and
       geoms carry their global positions (local and global coordinates coincide). The
       root hinge ignore3 (here rooty) is at the world origin, not at the torso as in
       gym's hopper; thigh, leg, foot hinges at z 1.05, 0.6, 0.1, ranges -150..0,
       -150..0, -45..45 degrees.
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
       Total 15.82 kg, as gym's hopper.
     - The importer ignores joint armature, damping and stiffness: none here.
     - Friction (a choice): Bullet multiplies the two bodies' frictions; Roboschool's
       geoms and its ground plane both say 0.8, so robot geoms and floor carry
       0.8 x 0.8 = 0.64 (MuJoCo takes the larger of the two, which is then 0.64).
     - Kept from Roboschool's XML for MuJoCo's own contact model (Bullet does not read
       them): condim 1 on the robot (the floor's condim 3 wins), margin 0.001, solimp,
       solref, contype/conaffinity 1.
     - Driven as Roboschool's (power 0.75 x power_coef 100 = 75 N m per joint), timestep
       0.0165/4 s, gravity 9.8, Euler. Actuators in Roboschool's joint order: thigh, leg,
       foot.
     - Numerics: no armature or solver setting is added; 1000 random episodes gave no
       NaN reset. Known limit: without armature the limbs are light and, flailing after
       a fall, spin at up to ~90 rad/s, where a 0.004125 s step is coarse; with the root
       hinge this far from the centre of mass the simulation then no longer conserves
       momentum (a fallen hopper run on past its fall can drift tens of metres). An
       episode ends at the fall, and while the hopper is upright the error measured
       small (docs/robots.md). -->
<mujoco model="hopper">
  <compiler angle="degree" inertiafromgeom="false"/>
  <option timestep="0.004125" gravity="0 0 -9.8" integrator="Euler"/>
  <size njmax="80" nconmax="20"/>
  <default>
    <joint armature="0" damping="0" stiffness="0" limited="true"
           solreflimit="0 -242.424" solimplimit="0.99 0.99 0.001"/>
    <geom contype="1" conaffinity="1" condim="1" margin="0.001" friction="0.64 0.1 0.1"
          solimp="0.8 0.8 0.01" solref="0.02 1" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light directional="true" pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="20 20 0.125" condim="3" conaffinity="1"
          friction="0.64 0.1 0.1" rgba="0.8 0.9 0.8 1"/>
    <site name="target" type="sphere" pos="3 0 0" size="1" rgba="0.2 0.8 0.2 0.2"/>
    <body name="torso" pos="0 0 0">
      <inertial pos="0 0 1.25" mass="3.66519" diaginertia="0.112644 0.112644 0.019792"/>
      <joint name="rootx" type="slide" axis="1 0 0" pos="0 0 0" limited="false"/>
      <joint name="rootz" type="slide" axis="0 0 1" pos="0 0 0" ref="1.25" limited="false"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0 0 0" limited="false"/>
      <geom name="torso_geom" type="capsule" fromto="0 0 1.45 0 0 1.05" size="0.05"/>
      <body name="thigh" pos="0 0 0">
        <inertial pos="0 0 0.825" mass="4.05789" diaginertia="0.145171 0.145171 0.0219126"/>
        <joint name="thigh_joint" type="hinge" axis="0 -1 0" pos="0 0 1.05" range="-150 0"/>
        <geom name="thigh_geom" type="capsule" fromto="0 0 1.05 0 0 0.6" size="0.05"/>
        <body name="leg" pos="0 0 0">
          <inertial pos="0 0 0.35" mass="2.78136" diaginertia="0.106897 0.106897 0.0118671"/>
          <joint name="leg_joint" type="hinge" axis="0 -1 0" pos="0 0 0.6" range="-150 0"/>
          <geom name="leg_geom" type="capsule" fromto="0 0 0.6 0 0 0.1" size="0.04"/>
          <body name="foot" pos="0 0 0">
            <inertial pos="0.065 0 0.1" mass="5.31557" diaginertia="0.0354372 0.171915 0.171915"/>
            <joint name="foot_joint" type="hinge" axis="0 -1 0" pos="0 0 0.1" range="-45 45"/>
            <geom name="foot_geom" type="capsule" fromto="-0.13 0 0.1 0.26 0 0.1" size="0.06"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="thigh" joint="thigh_joint" gear="75"/>
    <motor name="leg" joint="leg_joint" gear="75"/>
    <motor name="foot" joint="foot_joint" gear="75"/>
  </actuator>
</mujoco>
