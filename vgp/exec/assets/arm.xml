<!--
  A UR5e-like 6-DoF arm with a vacuum gripper, for both MuJoCo and Pinocchio
  (pin.buildModelFromMJCF). Link offsets and inertias follow MuJoCo Menagerie's
  universal_robots_ur5e/ur5e.xml; geometry is primitive (capsules and cylinders), no meshes.

  Frames: the jointless root body "base" stays at the origin with identity orientation, because
  Pinocchio ignores a jointless root body's pose (NOTES.md). vgp.exec.robot also composes
  MuJoCo's base pose with Pinocchio's explicitly, so a scene may still move the base.
  The tool centre point is the site "tcp" at the suction cup's face; its +z axis points out of
  the tool, so "tool pointing down" means tcp z = world -z.

  Everything of the arm is in the default class "arm" (childclass of the base) so a scene that
  includes this file keeps MuJoCo's defaults for its own geoms.
  Arm geoms collide with the scene (contype=2 conaffinity=1: a scene geom's default contype=1
  meets the arm's conaffinity) but not with each other (2 & 1 = 0 both ways), so a link that
  passes through a neighbouring box makes a contact the executor reports (issue 19). The base
  does not collide: it stands on the floor. Grasping is a weld, not friction. Bodies carry
  gravcomp="1" so the position servos do not sag (36 mm seen without); Pinocchio ignores the
  attribute.
-->
<mujoco model="vgp_ur5e_vacuum">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="arm">
      <joint axis="0 1 0" range="-6.28319 6.28319"/>
      <position ctrlrange="-6.28319 6.28319"/>
      <!-- Group 1 so a renderer can hide the arm (vision's top view). -->
      <geom contype="2" conaffinity="1" density="0" group="1"/>
      <!-- Menagerie's servo gains and torque limits (UR's published joint torques). -->
      <default class="size3">
        <joint armature="0.1" damping="200"/>
        <position kp="3500" forcerange="-150 150"/>
        <default class="size3_limited">
          <joint range="-3.1415 3.1415"/>
          <position ctrlrange="-3.1415 3.1415"/>
        </default>
      </default>
      <default class="size1">
        <joint armature="0.1" damping="15"/>
        <position kp="3000" forcerange="-28 28"/>
      </default>
      <default class="link">
        <geom type="capsule" material="linkgray"/>
      </default>
      <default class="joint_housing">
        <geom type="cylinder" material="urblue"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="black" rgba="0.033 0.033 0.033 1"/>
    <material name="linkgray" specular="0.5" shininess="0.25" rgba="0.82 0.82 0.82 1"/>
    <material name="urblue" specular="0.5" shininess="0.25" rgba="0.49 0.678 0.8 1"/>
    <material name="cup" rgba="0.85 0.35 0.1 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="arm">
      <inertial mass="4.0" pos="0 0 0" diaginertia="0.00443333156 0.00443333156 0.0072"/>
      <geom type="cylinder" size="0.075 0.045" pos="0 0 0.045" material="black"
          contype="0" conaffinity="0"/>
      <body name="shoulder_link" pos="0 0 0.163" gravcomp="1">
        <inertial mass="3.7" pos="0 0 0" diaginertia="0.0102675 0.0102675 0.00666"/>
        <joint name="shoulder_pan_joint" class="size3" axis="0 0 1"/>
        <geom class="joint_housing" size="0.06 0.06" pos="0 0 -0.04"/>
        <body name="upper_arm_link" pos="0 0.138 0" quat="1 0 1 0" gravcomp="1">
          <inertial mass="8.393" pos="0 0 0.2125" diaginertia="0.133886 0.133886 0.0151074"/>
          <joint name="shoulder_lift_joint" class="size3"/>
          <geom class="joint_housing" size="0.06 0.06" pos="0 -0.04 0" quat="1 1 0 0"/>
          <geom class="link" size="0.05 0.2" pos="0 0 0.2"/>
          <body name="forearm_link" pos="0 -0.131 0.425" gravcomp="1">
            <inertial mass="2.275" pos="0 0 0.196" diaginertia="0.0311796 0.0311796 0.004095"/>
            <joint name="elbow_joint" class="size3_limited"/>
            <geom class="joint_housing" size="0.055 0.06" pos="0 0.08 0" quat="1 1 0 0"/>
            <geom class="link" size="0.038 0.19" pos="0 0 0.2"/>
            <body name="wrist_1_link" pos="0 0 0.392" quat="1 0 1 0" gravcomp="1">
              <inertial mass="1.219" pos="0 0.127 0" diaginertia="0.0025599 0.0025599 0.0021942"/>
              <joint name="wrist_1_joint" class="size1"/>
              <geom class="joint_housing" size="0.04 0.07" pos="0 0.05 0" quat="1 1 0 0"/>
              <body name="wrist_2_link" pos="0 0.127 0" gravcomp="1">
                <inertial mass="1.219" pos="0 0 0.1" diaginertia="0.0025599 0.0025599 0.0021942"/>
                <joint name="wrist_2_joint" class="size1" axis="0 0 1"/>
                <geom class="joint_housing" size="0.04 0.06" pos="0 0 0.04"/>
                <geom class="joint_housing" size="0.04 0.04" pos="0 0.02 0.1" quat="1 1 0 0"/>
                <body name="wrist_3_link" pos="0 0 0.1" gravcomp="1">
                  <inertial mass="0.1889" pos="0 0.0771683 0" quat="1 0 0 1"
                      diaginertia="0.000132134 9.90863e-05 9.90863e-05"/>
                  <joint name="wrist_3_joint" class="size1"/>
                  <geom type="cylinder" size="0.04 0.02" pos="0 0.08 0" quat="1 1 0 0"
                      material="linkgray"/>
                  <!-- Vacuum gripper on the flange (Menagerie's attachment_site pose): +z out. -->
                  <body name="gripper" pos="0 0.1 0" quat="-1 1 0 0" gravcomp="1">
                    <inertial mass="0.25" pos="0 0 0.04" diaginertia="0.0002 0.0002 0.0001"/>
                    <geom type="cylinder" size="0.03 0.02" pos="0 0 0.02" material="black"/>
                    <!-- The stem, the cup and the tcp move out together when a scene
                         lengthens the tool (vgp.exec.robot.lengthen_tool). -->
                    <geom name="tool_stem" type="cylinder" size="0.008 0.025" pos="0 0 0.065"
                        material="linkgray"/>
                    <geom name="tool_cup" type="cylinder" size="0.016 0.005" pos="0 0 0.095"
                        material="cup"/>
                    <site name="tcp" pos="0 0 0.1" size="0.004" rgba="1 0 0 1" group="4"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="size3" name="shoulder_pan" joint="shoulder_pan_joint"/>
    <position class="size3" name="shoulder_lift" joint="shoulder_lift_joint"/>
    <position class="size3_limited" name="elbow" joint="elbow_joint"/>
    <position class="size1" name="wrist_1" joint="wrist_1_joint"/>
    <position class="size1" name="wrist_2" joint="wrist_2_joint"/>
    <position class="size1" name="wrist_3" joint="wrist_3_joint"/>
  </actuator>
</mujoco>
