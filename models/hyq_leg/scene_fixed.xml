<!-- The paper's experiments (§5): the leg fixed to a table, the foot off the ground. -->
<mujoco model="hyq_leg_fixed">
  <option timestep="0.001" integrator="implicitfast"/>
  <statistic center="0 0 0.7" extent="0.8"/>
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
    <geom name="floor" type="plane" size="2 2 0.05" material="grid"/>
    <body name="table" pos="0 0 1.0">
      <geom name="table_top" type="box" size="0.3 0.15 0.02" pos="-0.2 0 0.08" rgba="0.55 0.4 0.25 1"
            contype="0" conaffinity="0"/>
      <attach model="leg" body="hip_assembly" prefix="leg/"/>
    </body>
    <!-- the video's camera: 1 m from the leg, 10° from above, so the leg fills two thirds of the frame's height with
         the table above it and the floor behind it -->
    <camera name="side" pos="0 -0.985 0.95" xyaxes="1 0 0 0 0.174 0.985"/>
  </worldbody>
  <keyframe>
    <key name="home" qpos="-0.5235987755982988 1.0471975511965976 0"/>
  </keyframe>
</mujoco>
