<!-- The ssargsim work cell: table, drop-bin material, lights and floor.
     The UR5e, the Robotiq 2F-85, the D435i camera, the bin walls and the objects are added in
     code (ssargsim/sim/cell.py) so that their geometry follows CellConfig. -->
<mujoco model="ssargsim_cell">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast" cone="elliptic" impratio="10"/>
  <statistic center="0.35 0 0.2" extent="1.2"/>
  <visual>
    <headlight diffuse="0.3 0.3 0.3" ambient="0.25 0.25 0.25" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-25"/>
    <quality shadowsize="4096"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
      markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.1"/>
    <material name="table" rgba="0.62 0.58 0.52 1" specular="0.1"/>
    <material name="bin" rgba="0.25 0.45 0.75 1" specular="0.2"/>
  </asset>
  <worldbody>
    <light name="top" pos="0.5 0 2.0" dir="0 0 -1" diffuse="0.35 0.35 0.35" directional="true" castshadow="false"/>
    <light name="key" pos="1.2 -1.0 1.8" dir="-0.5 0.4 -0.8" diffuse="0.3 0.3 0.3" castshadow="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 -0.75" material="groundplane"/>
  </worldbody>
</mujoco>
