<!--
  HyQ leg prototype (Leg V1): hip and knee flexion/extension, each driven by an asymmetric hydraulic cylinder mounted
  in a triangle between two links. The robot only: scene_fixed.xml and scene_slider.xml attach it to a table or to a
  vertical slider. Every number is sourced in README.md (paper, datasheet row, or estimate).

  Conventions: x forward, z up, joint axes +y. q_hip = 0 with the femur pointing straight down; q_hip > 0 swings the
  femur backward (hip extension). q_knee = 0 with the tibia in line with the femur; q_knee > 0 folds the tibia
  backward (knee flexion, the knee points forward). These are the joint angles of the datasheet's (IROS10) cylinder
  length formulas.

  Each cylinder is a spatial tendon between its two pins: its length is the pin-to-pin length c, its Jacobian the
  lever arm dc/dq, and a motor on it turns the hydraulic force (positive: extending) into joint torques. The tendon
  range is the 70 mm stroke (the cylinder's end stops); the tendon damping and armature are the cylinder's viscous
  friction and moving mass; the tendon frictionloss is the dry friction level, set each step by hyq_mj.
-->
<mujoco model="hyq_leg">
  <compiler angle="degree" autolimits="true"/>

  <default>
    <default class="hyq_leg">
      <joint type="hinge" axis="0 1 0" damping="0.05" solreflimit="0.002 1" solimplimit="0.95 0.99 0.001"/>
      <geom contype="0" conaffinity="0" group="2" density="0"/>
      <site group="3" size="0.006" rgba="0.9 0.6 0.1 1"/>
      <default class="hip">
        <joint range="-70 50"/>
      </default>
      <default class="knee">
        <joint range="20 140"/>
      </default>
      <default class="foot_spring">
        <joint type="slide" axis="0 0 1" range="-0.005 0.015" stiffness="12000" damping="10"/>
      </default>
      <default class="cylinder">
        <tendon width="0.008" rgba="0.25 0.45 0.85 1" damping="500" armature="0.1" frictionloss="75"
                solreflimit="0.002 1" solimplimit="0.95 0.99 0.001"
                solreffriction="0.005 1" solimpfriction="0.9999 0.9999 0.001"/>
      </default>
      <default class="link">
        <geom type="capsule" size="0.022" rgba="0.7 0.7 0.72 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" contype="1" conaffinity="1" group="1" rgba="0.15 0.15 0.15 1"
              friction="1.0 0.005 0.0001" solref="0.005 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="hip_assembly" childclass="hyq_leg">
      <inertial pos="0 0 0.03" mass="2.1" diaginertia="0.006 0.006 0.004"/>
      <geom name="hip_housing" type="box" size="0.05 0.05 0.04" pos="0 0 0.04" rgba="0.5 0.5 0.55 1"/>
      <site name="hip_cylinder_base" pos="0.030477 0.03 0.022191"/>
      <body name="femur">
        <joint name="hip" class="hip"/>
        <inertial pos="0 0 -0.129" mass="1.5" diaginertia="0.019 0.019 0.002"/>
        <geom name="femur" class="link" fromto="0 0 0 0 0 -0.3"/>
        <site name="hip_cylinder_rod" pos="0.031977 0.03 -0.302716"/>
        <site name="knee_cylinder_base" pos="0.049982 -0.03 -0.000036"/>
        <body name="tibia" pos="0 0 -0.3">
          <joint name="knee" class="knee"/>
          <inertial pos="0 0 -0.0952" mass="0.75" diaginertia="0.0047 0.0047 0.0005"/>
          <geom name="tibia" class="link" size="0.015" fromto="0 0 0 0 0 -0.28"/>
          <site name="knee_cylinder_rod" pos="0.000735 -0.03 -0.038993"/>
          <body name="foot" pos="0 0 -0.3">
            <joint name="foot_spring" class="foot_spring"/>
            <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
            <geom name="foot" class="foot"/>
            <site name="foot" pos="0 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- range: closed pin-to-pin length and closed length + 70 mm stroke (README, "Cylinder mounting"). -->
    <spatial name="hip_cylinder" class="cylinder" range="0.27665 0.34665">
      <site site="hip_cylinder_base"/>
      <site site="hip_cylinder_rod"/>
    </spatial>
    <spatial name="knee_cylinder" class="cylinder" range="0.27675 0.34675">
      <site site="knee_cylinder_base"/>
      <site site="knee_cylinder_rod"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- ctrl is the cylinder force in N (positive: extending), computed by hyq_mj's hydraulics each step. -->
    <motor name="hip_cylinder" tendon="hip_cylinder"/>
    <motor name="knee_cylinder" tendon="knee_cylinder"/>
  </actuator>
</mujoco>
