<!--
  The leg on a vertical slider (paper §2.1, Fig. 1): a carriage on a vertical guide carries the hip and the trunk
  mass; the foot, a hemisphere of visco-elastic rubber on a spring, touches the floor.
-->
<mujoco model="hyq_leg_slider">
  <option timestep="0.001" integrator="implicitfast"/>
  <statistic center="0 0 0.5" extent="0.9"/>
  <visual>
    <global azimuth="90" elevation="-10"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <model name="leg" file="leg.xml"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.52 0.66 0.82" rgb2="0.16 0.2 0.26" width="512"
             height="3072"/>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256" rgb1="0.2 0.3 0.4" rgb2="0.3 0.4 0.5"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.5 -1.5 2.5" dir="-0.2 0.6 -1"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="grid" friction="1.0 0.005 0.0001"/>
    <!-- the guide (drawn only: no contact, no mass) behind the carriage, so that it does not hide the leg -->
    <geom name="slider_guide" type="box" size="0.015 0.015 0.6" pos="-0.09 0.095 0.6" rgba="0.4 0.4 0.4 1"
          contype="0" conaffinity="0"/>
    <body name="carriage" pos="0 0 0">
      <!-- IROS10 §IV-A: carriage and leg attachment 3.1 kg; the hip assembly adds 2.1 kg: 7.5 kg with the leg. -->
      <joint name="slider" type="slide" axis="0 0 1" range="0.1 1.0" damping="5" frictionloss="5"/>
      <inertial pos="-0.06 0 0.05" mass="3.1" diaginertia="0.02 0.02 0.02"/>
      <geom name="carriage" type="box" size="0.03 0.08 0.06" pos="-0.06 0 0.05" rgba="0.35 0.35 0.4 1"
            contype="0" conaffinity="0"/>
      <attach model="leg" body="hip_assembly" prefix="leg/"/>
      <!-- the video's camera follows the carriage (mode track: a fixed offset in the world frame), 1 m from the leg,
           10° from above -->
      <camera name="side" mode="track" pos="0 -0.985 -0.05" xyaxes="1 0 0 0 0.174 0.985"/>
    </body>
  </worldbody>
  <keyframe>
    <!-- standing: hip -30°, knee 60°, foot spring loaded by the 7.5 kg, slider height to match -->
    <key name="home" qpos="0.55 -0.5235987755982988 1.0471975511965976 0.006"/>
  </keyframe>
</mujoco>
