<!--
  Kinova Gen3 Lite, 6-DOF, with its 2-finger gripper base as one rigid body: the arm of
  002 (see shared/reference/robots.md). This file is the *nominal* model, written from
  Kinova's published description (ros_kortex gen3_lite_macro.xacro): what the controller
  may believe. The plant's hidden differences (current/torque ratios, Coulomb friction,
  COM offsets, current noise: hardware/kinova_plant.py) are applied elsewhere, never here.

  Kinematics. Each body sits where the URDF joint origin puts it: pos = xyz, and the
  orientation from rpy. URDF rpy is roll about the fixed x, then pitch about the fixed y,
  then yaw about the fixed z: R = Rz(yaw) Ry(pitch) Rx(roll). MuJoCo's default euler is
  the intrinsic "xyz" sequence, which is a different convention in general; every origin
  here turns about one axis only, but the quats below are computed from R anyway (from the
  published, rounded angles 1.5708 and -3.1416, not exact pi/2 and pi), so the file does
  not depend on eulerseq. All joint axes are local z (MJCF default). At q = 0 the
  end-effector link origin is at (0.0570, -0.0100, 0.8732) m in the base frame = world.

  Dynamics. Every body carries an explicit <inertial> (pinocchio ignores geom masses):
  mass, COM and the full inertia tensor about the COM from the table, in MJCF's
  fullinertia order "ixx iyy izz ixy ixz iyz" (the table lists ixx ixy ixz iyy iyz izz).
  No armature, damping or friction: the published model has none.

  Mass. robots.md's 3.84 kg is the six moving links, shoulder .. upper_wrist
  (3.8429 kg): it excludes the fixed base (1.1461 kg) and the gripper (0.1395 kg). All of
  this file: 5.1285 kg; moving (what joints carry): 3.9824 kg.

  Gripper. end_effector_link has no inertial of its own (as published). The 2-finger
  gripper base is welded at its origin (as in the gripper's URDF, gripper_base_joint
  xyz 0 0 0) and is the body "tool_mount": 0.1395 kg, COM (4.03e-6, 1.08e-5, 0.041397) m
  in the end-effector frame. The published data give no inertia tensor for it: the one
  below is a solid cylinder of r = 35 mm, h = 83 mm about its COM (an estimate). The
  fingers are not modelled as joints (robots.md): one rigid body, visual fingers.

  Tool frame. Site "tool_frame" (the published tool_frame link): 0.130 m along the
  end-effector z, rotated pi/2 about z. It is not called "tool": scenes' builders add
  their own site "tool" at the held part's tip (scenes/base.py TOOL_SITE).

  Conventions shared with the AdeptOne (scenes/base.py): body "tool_mount" with site
  "ft_site" at its origin and site "mount" where a tool's top face attaches; default
  class "contact". tool_mount is turned pi about x from the end-effector link so that, as
  on the AdeptOne, a tool hangs along tool_mount -z (the gripper's approach direction,
  end-effector +z) and ft_site's +z points back up the arm. "mount" is at the grip point,
  the tool frame's origin (0.130 m out). Parts added below tool_mount are children of the
  gripper body, so they never collide with it (parent-child contacts are excluded).

  The real arm has no wrist F/T sensor. The sensors on ft_site below are the simulation's
  ground truth of the force on tool_mount's subtree (gripper + tool), for checking the
  estimate from currents (hardware/kinova_wrench.py): no controller or estimator may read them.

  Effort limits (N m) as each motor's ctrlrange and each joint's actuatorfrcrange.
  Velocity limits and 002's nominal motion limits are in <custom> (MuJoCo has none).
-->
<mujoco model="kinova_gen3_lite">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.85 0.85 0.85 1"/>
    </default>
    <!-- Engineering notes: stiffest allowed solref at 1 ms, tight solimp, zero margin. -->
    <default class="contact">
      <geom contype="1" conaffinity="1" condim="3" friction="0.3 0.005 0.0001"
            solref="0.002 1" solimp="0.95 0.99 0.0005" margin="0" gap="0" group="2"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <inertial pos="0.00244324 0.00015573 0.08616742" mass="1.14608471"
                fullinertia="0.00335854 0.003311 0.00077158 3.9e-7 0.00010989 1.91e-6"/>
      <geom class="visual" type="capsule" size="0.045" fromto="0 0 0.02 0 0 0.12825"/>

      <!-- joint_1: xyz 0 0 0.12825, rpy 0 0 0 -->
      <body name="shoulder" pos="0 0 0.12825">
        <joint name="joint_1" range="-2.68 2.68" actuatorfrcrange="-10 10"/>
        <inertial pos="2.477e-5 0.02213531 0.09937686" mass="0.95974404"
                  fullinertia="0.00165947 0.00140355 0.00089493 2e-8 3.6e-7 0.00034927"/>
        <geom class="visual" type="capsule" size="0.04" fromto="0 0 0 0 -0.03 0.115"/>

        <!-- joint_2: xyz 0 -0.03 0.115, rpy 1.5708 0 0 -->
        <body name="arm" pos="0 -0.03 0.115" quat="0.707105482511 0.707108079859 0 0">
          <joint name="joint_2" range="-2.61 2.61" actuatorfrcrange="-14 14"/>
          <inertial pos="0.02998299 0.21154808 0.0453031" mass="1.17756164"
                    fullinertia="0.01149277 0.00102851 0.01133492 1e-6 1.6e-7 0.00140765"/>
          <geom class="visual" type="capsule" size="0.04" fromto="0 0 0 0 0.28 0"/>

          <!-- joint_3: xyz 0 0.28 0, rpy -3.1416 0 0 -->
          <body name="forearm" pos="0 0.28 0" quat="3.67320510335e-06 0.999999999993 0 0">
            <joint name="joint_3" range="-2.61 2.61" actuatorfrcrange="-10 10"/>
            <inertial pos="0.0301559 0.09502206 0.0073555" mass="0.59767669"
                      fullinertia="0.00163256 0.00029798 0.00169091 7.11e-6 1.54e-6 9.587e-5"/>
            <geom class="visual" type="capsule" size="0.035" fromto="0 0 0 0 -0.14 0.02"/>

            <!-- joint_4: xyz 0 -0.14 0.02, rpy 1.5708 0 0 -->
            <body name="lower_wrist" pos="0 -0.14 0.02" quat="0.707105482511 0.707108079859 0 0">
              <joint name="joint_4" range="-2.6 2.6" actuatorfrcrange="-7 7"/>
              <inertial pos="0.00575149 0.01000443 0.08719207" mass="0.52693412"
                        fullinertia="0.00069098 0.00078519 0.00034115 2.4e-7 0.00016483 7.4e-7"/>
              <geom class="visual" type="capsule" size="0.035" fromto="0 0 0 0.0285 0 0.105"/>

              <!-- joint_5: xyz 0.0285 0 0.105, rpy 0 1.5708 0 -->
              <body name="upper_wrist" pos="0.0285 0 0.105" quat="0.707105482511 0 0.707108079859 0">
                <joint name="joint_5" range="-2.53 2.53" actuatorfrcrange="-7 7"/>
                <inertial pos="0.08056517 0.00980409 0.01872799" mass="0.58097325"
                          fullinertia="0.00021268 0.00106371 0.00108465 5.21e-6 2.91e-6 1.1e-7"/>
                <geom class="visual" type="capsule" size="0.035" fromto="0 0 0 -0.105 0 0.0285"/>

                <!-- joint_6: xyz -0.105 0 0.0285, rpy 0 -1.5708 0 -->
                <body name="end_effector_link" pos="-0.105 0 0.0285"
                      quat="0.707105482511 0 -0.707108079859 0">
                  <joint name="joint_6" range="-2.6 2.6" actuatorfrcrange="-7 7"/>
                  <!-- no inertial of its own (published): the gripper is tool_mount -->
                  <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                  <!-- tool_frame: xyz 0 0 0.130, rpy 0 0 pi/2 -->
                  <site name="tool_frame" pos="0 0 0.13" quat="0.707106781187 0 0 0.707106781187"
                        size="0.005"/>

                  <!-- the 2-finger gripper base, one rigid body, turned pi about x -->
                  <body name="tool_mount" pos="0 0 0" quat="0 1 0 0">
                    <inertial pos="4.03e-6 -1.08e-5 -0.041397" mass="0.1395"
                              diaginertia="0.000122807 0.000122807 8.54438e-5"/>
                    <site name="ft_site" pos="0 0 0" size="0.01"/>
                    <site name="mount" pos="0 0 -0.13" size="0.005"/>
                    <geom class="contact" type="cylinder" size="0.035 0.0415" pos="0 0 -0.0415"
                          rgba="0.25 0.25 0.28 1"/>
                    <geom class="visual" type="box" size="0.008 0.004 0.025" pos="0 0.022 -0.11"
                          rgba="0.2 0.2 0.2 1"/>
                    <geom class="visual" type="box" size="0.008 0.004 0.025" pos="0 -0.022 -0.11"
                          rgba="0.2 0.2 0.2 1"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <custom>
    <!-- published joint velocity limits (rad/s), and 002's nominal motion limits -->
    <numeric name="velocity_limit" data="1.6 1.6 1.6 1.6 1.6 3.2"/>
    <numeric name="nominal_velocity" data="0.5 0.5 0.5 0.5 0.5 0.5"/>
    <numeric name="nominal_acceleration" data="1.0 0.5 0.4 1.0 10 10"/>
  </custom>

  <actuator>
    <!-- joint torques (N m), limited to the published efforts -->
    <motor name="m1" joint="joint_1" gear="1" ctrlrange="-10 10"/>
    <motor name="m2" joint="joint_2" gear="1" ctrlrange="-14 14"/>
    <motor name="m3" joint="joint_3" gear="1" ctrlrange="-10 10"/>
    <motor name="m4" joint="joint_4" gear="1" ctrlrange="-7 7"/>
    <motor name="m5" joint="joint_5" gear="1" ctrlrange="-7 7"/>
    <motor name="m6" joint="joint_6" gear="1" ctrlrange="-7 7"/>
  </actuator>

  <sensor>
    <!-- simulation ground truth only (the real arm has no F/T sensor): see the header -->
    <force name="true_force" site="ft_site"/>
    <torque name="true_torque" site="ft_site"/>
  </sensor>
</mujoco>
