<!-- The tabletop arena. The table's top surface is the plane z = 0; a rim keeps
     anything that slides or rolls from leaving it. The sixteen slot sites are the
     places where blocks stand on the table at reset (tabletop.scenario.MAX_BLOCKS).
     Invisible walls continue the rim upwards, so nothing is ever lost off the edge.
     Physics options live here because the arena is the root of every model. -->
<mujoco model="tabletop">
  <compiler angle="radian" boundmass="1e-5" boundinertia="1e-11"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal" iterations="50" ls_iterations="20"
          sleep_tolerance="1e-3">
    <flag sleep="enable"/>
  </option>
  <size memory="8M"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <map znear="0.01"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.35 0.35 0.35" specular="0 0 0"/>
    <quality shadowsize="1024"/>
  </visual>
  <default>
    <geom friction="0.9 0.005 0.0001"/>
    <default class="rim">
      <geom type="box" rgba="0.45 0.30 0.18 1"/>
    </default>
    <default class="wall">
      <geom type="box" rgba="1 1 1 0" group="3"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
  </default>
  <asset>
    <material name="wood" rgba="0.72 0.56 0.38 1" specular="0.1"/>
    <material name="floor" rgba="0.80 0.80 0.82 1"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0.3 -0.3 1.5" dir="-0.2 0.2 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <camera name="overview" pos="0 -0.78 0.62" xyaxes="1 0 0 0 0.62 0.78" fovy="45"/>
    <camera name="top" pos="0 0 1.2" xyaxes="1 0 0 0 1 0" fovy="40"/>
    <camera name="closeup" pos="0 -0.12 0.28" xyaxes="1 0 0 0 0.632 0.775" fovy="50"/>
    <!-- every slot and a tower of seven on any of them: what a recording's camera panel shows -->
    <camera name="workspace" pos="0 -0.45 0.45" xyaxes="1 0 0 0 0.551 0.835" fovy="50"/>
    <geom name="floor" type="plane" size="2 2 0.1" pos="0 0 -0.75" material="floor"/>
    <geom name="table" type="box" size="0.38 0.30 0.02" pos="0 0 -0.02" material="wood"/>
    <geom name="rim_east" class="rim" size="0.01 0.31 0.03" pos="0.39 0 0.01"/>
    <geom name="rim_west" class="rim" size="0.01 0.31 0.03" pos="-0.39 0 0.01"/>
    <geom name="rim_north" class="rim" size="0.40 0.01 0.03" pos="0 0.31 0.01"/>
    <geom name="rim_south" class="rim" size="0.40 0.01 0.03" pos="0 -0.31 0.01"/>
    <!-- Invisible walls above the rim, 1 m high: a block falling off a tall tower stays on the table. -->
    <geom name="wall_east" class="wall" size="0.01 0.31 0.48" pos="0.39 0 0.52"/>
    <geom name="wall_west" class="wall" size="0.01 0.31 0.48" pos="-0.39 0 0.52"/>
    <geom name="wall_north" class="wall" size="0.40 0.01 0.48" pos="0 0.31 0.52"/>
    <geom name="wall_south" class="wall" size="0.40 0.01 0.48" pos="0 -0.31 0.52"/>
    <geom name="leg_ne" class="visual" type="cylinder" size="0.02 0.365" pos="0.34 0.26 -0.405" material="wood"/>
    <geom name="leg_nw" class="visual" type="cylinder" size="0.02 0.365" pos="-0.34 0.26 -0.405" material="wood"/>
    <geom name="leg_se" class="visual" type="cylinder" size="0.02 0.365" pos="0.34 -0.26 -0.405" material="wood"/>
    <geom name="leg_sw" class="visual" type="cylinder" size="0.02 0.365" pos="-0.34 -0.26 -0.405" material="wood"/>
    <!-- Slots: a 4 x 4 grid, row by row; 0.16 m apart in x and 0.13 m in y, room for the largest block. -->
    <site name="slot_0" pos="-0.24 0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_1" pos="-0.08 0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_2" pos="0.08 0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_3" pos="0.24 0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_4" pos="-0.24 0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_5" pos="-0.08 0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_6" pos="0.08 0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_7" pos="0.24 0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_8" pos="-0.24 -0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_9" pos="-0.08 -0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_10" pos="0.08 -0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_11" pos="0.24 -0.065 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_12" pos="-0.24 -0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_13" pos="-0.08 -0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_14" pos="0.08 -0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
    <site name="slot_15" pos="0.24 -0.195 0" size="0.005" rgba="0 0 0 0" group="3"/>
  </worldbody>
</mujoco>
