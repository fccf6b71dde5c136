<!-- HalfCheetah for mctspo (MuJoCo 2.2): Roboschool's half_cheetah.xml as Bullet's MJCF
     importer built it. The rules are those of the upstream importer (bullet3's
     BulletMJCFImporter); the Bullet fork Roboschool was built against could not be read.
     - Geometry and joint ranges are Roboschool's: gym's cheetah with fthigh -1.5..0.8,
       fshin -1.2..1.1 and ffoot -3.1..-0.3 rad.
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
       Roboschool gives bfoot and ffoot an explicit <inertial mass="10"/> (no pos, no
       inertia): Bullet keeps 10 kg and puts them, like every body here, at the joint.
       The importer reads neither settotalmass nor density.
     - The importer ignores joint armature, damping and stiffness: none here (gym's
       cheetah stands on stiffness 240/180/120/180/120/60).
     - Friction (a choice): Bullet multiplies the two bodies' frictions; Roboschool's
       geoms and its ground plane both say 0.8, so robot geoms and floor carry
       0.8 x 0.8 = 0.64 (MuJoCo takes the larger of the two, which is then 0.64).
     - Kept from Roboschool's XML for MuJoCo's own contact model (Bullet does not read
       them): condim 3, solimp, solref, and
       conaffinity 0 on the robot (no self-collision; only the floor collides with it).
     - Driven as Roboschool's (power 0.9 x power_coef 120, 90, 60, 140, 60, 30 = 108, 81,
       54, 126, 54, 27 N m), timestep 0.0165/4 s, gravity 9.8, Euler. Actuators in
       Roboschool's joint order: bthigh, bshin, bfoot, fthigh, fshin, ffoot. -->
<mujoco model="half_cheetah">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.004125" gravity="0 0 -9.8" integrator="Euler"/>
  <size njmax="100" nconmax="25"/>
  <default>
    <joint armature="0" damping="0" stiffness="0" limited="true" solreflimit="0 -242.424" solimplimit="0.99 0.99 0.001"/>
    <geom contype="1" conaffinity="0" condim="3" friction="0.64 0.1 0.1" solimp="0.0 0.8 0.01"
          solref="0.02 1" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light directional="true" pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1" condim="3"
          friction="0.64 0.1 0.1" rgba="0.8 0.9 0.8 1"/>
    <site name="target" type="sphere" pos="3 0 0" size="1" rgba="0.2 0.8 0.2 0.2"/>
    <body name="torso" pos="0 0 0.7">
      <inertial pos="0 0 0" mass="9.45733" diaginertia="0.11851 1.56463 1.49276"/>
      <joint name="rootx" type="slide" axis="1 0 0" pos="0 0 0" limited="false"/>
      <joint name="rootz" type="slide" axis="0 0 1" pos="0 0 0" limited="false"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0 0 0" limited="false"/>
      <geom name="torso_geom" type="capsule" fromto="-0.5 0 0 0.5 0 0" size="0.046"/>
      <geom name="head" type="capsule" pos="0.6 0 0.1" axisangle="0 1 0 0.87" size="0.046 0.15"/>
      <body name="bthigh" pos="-0.5 0 0">
        <inertial pos="0 0 0" mass="2.33553" diaginertia="0.026653 0.0432892 0.0199309"/>
        <joint name="bthigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.52 1.05"/>
        <geom name="bthigh_geom" type="capsule" pos="0.1 0 -0.13" axisangle="0 1 0 -3.8"
              size="0.046 0.145"/>
        <body name="bshin" pos="0.16 0 -0.25">
          <inertial pos="0 0 0" mass="2.402" diaginertia="0.0148346 0.0439253 0.0324791"/>
          <joint name="bshin" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.785 0.785"/>
          <geom name="bshin_geom" type="capsule" pos="-0.14 0 -0.07" axisangle="0 1 0 -2.03"
                size="0.046 0.15"/>
          <body name="bfoot" pos="-0.28 0 -0.14">
            <inertial pos="0 0 0" mass="10" diaginertia="0.0792771 0.0944602 0.0292898"/>
            <joint name="bfoot" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.4 0.785"/>
            <geom name="bfoot_geom" type="capsule" pos="0.03 0 -0.097" axisangle="0 1 0 -0.27"
                  size="0.046 0.094"/>
          </body>
        </body>
      </body>
      <body name="fthigh" pos="0.5 0 0">
        <inertial pos="0 0 0" mass="2.17598" diaginertia="0.0245668 0.0350762 0.013579"/>
        <joint name="fthigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-1.5 0.8"/>
        <geom name="fthigh_geom" type="capsule" pos="-0.07 0 -0.12" axisangle="0 1 0 0.52"
              size="0.046 0.133"/>
        <body name="fshin" pos="-0.14 0 -0.24">
          <inertial pos="0 0 0" mass="1.81701" diaginertia="0.0151693 0.0231691 0.010563"/>
          <joint name="fshin" type="hinge" axis="0 1 0" pos="0 0 0" range="-1.2 1.1"/>
          <geom name="fshin_geom" type="capsule" pos="0.065 0 -0.09" axisangle="0 1 0 -0.6"
                size="0.046 0.106"/>
          <body name="ffoot" pos="0.13 0 -0.18">
            <inertial pos="0 0 0" mass="10" diaginertia="0.0564331 0.0850624 0.042736"/>
            <joint name="ffoot" type="hinge" axis="0 1 0" pos="0 0 0" range="-3.1 -0.3"/>
            <geom name="ffoot_geom" type="capsule" pos="0.045 0 -0.07" axisangle="0 1 0 -0.6"
                  size="0.046 0.07"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="bthigh" joint="bthigh" gear="108"/>
    <motor name="bshin" joint="bshin" gear="81"/>
    <motor name="bfoot" joint="bfoot" gear="54"/>
    <motor name="fthigh" joint="fthigh" gear="126"/>
    <motor name="fshin" joint="fshin" gear="54"/>
    <motor name="ffoot" joint="ffoot" gear="27"/>
  </actuator>
</mujoco>
