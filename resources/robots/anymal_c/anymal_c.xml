<!-- ANYmal C with a landing net, written by generate_mjcf.py from the facts in
     README.md beside this file (URDF masses, inertias, joint placements and limits). Do not edit
     by hand: change the generator and run it again. -->
<mujoco model="anymal_c_catch">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="10" ls_iterations="20" cone="pyramidal"/>
  <default>
    <joint damping="0.0" armature="0.01" frictionloss="0.0"/>
    <geom friction="1.0 0.005 0.0001" solref="0.005 1" condim="3"/>
    <default class="collision">
      <geom contype="2" conaffinity="1" group="3" rgba="0.8 0.3 0.1 1" density="0"/>
    </default>
    <default class="foot">
      <geom contype="2" conaffinity="1" group="3" rgba="0.1 0.1 0.1 1" density="0"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0" rgba="0.25 0.25 0.25 1"/>
    </default>
    <default class="net">
      <geom contype="0" conaffinity="0" group="1" rgba="0.1 0.6 0.2 1"/>
    </default>
  </default>
  <asset>
    <hfield name="terrain" nrow="2" ncol="2" size="1 1 0.01 0.1"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.35 0.4 0.45" rgb2="0.45 0.5 0.55" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="40 40" reflectance="0.0"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="terrain" type="hfield" hfield="terrain" material="grid" contype="1" conaffinity="2"/>
    <body name="base" pos="0 0 0.6">
      <freejoint name="root"/>
      <inertial pos="-0.0178 -0.0002 0.0085" mass="26.373" fullinertia="0.2167 1.7852 1.8337 0.0092 0.0589 -0.0002"/>
      <geom name="base_collision" class="collision" type="box" size="0.375 0.1 0.1" rgba="0.85 0.85 0.85 1"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <!-- looks along base +x pitched up 20 deg (towards throws arriving at net height) -->
      <camera name="event_camera" pos="0.41 0 0.06" xyaxes="0 -1 0 -0.34202 0 0.93969" fovy="73.74"/>
      <site name="event_camera" pos="0.41 0 0.06" size="0.015" rgba="0 0 1 1"/>
      
      <body name="NET" pos="0 0 0">
        <geom class="net" type="capsule" size="0.012" fromto="0 0 0.1 0 0 0.35" mass="0.25"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 0.15 0.5 0 0.138582 0.557403" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 0.138582 0.557403 0 0.106066 0.606066" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 0.106066 0.606066 0 0.0574025 0.638582" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 0.0574025 0.638582 0 9.18485e-18 0.65" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 9.18485e-18 0.65 0 -0.0574025 0.638582" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -0.0574025 0.638582 0 -0.106066 0.606066" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -0.106066 0.606066 0 -0.138582 0.557403" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -0.138582 0.557403 0 -0.15 0.5" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -0.15 0.5 0 -0.138582 0.442597" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -0.138582 0.442597 0 -0.106066 0.393934" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -0.106066 0.393934 0 -0.0574025 0.361418" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -0.0574025 0.361418 0 -2.75546e-17 0.35" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 -2.75546e-17 0.35 0 0.0574025 0.361418" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 0.0574025 0.361418 0 0.106066 0.393934" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 0.106066 0.393934 0 0.138582 0.442597" mass="0.02"/>
        <geom class="net" type="capsule" size="0.008" fromto="0 0.138582 0.442597 0 0.15 0.5" mass="0.02"/>
        <geom class="net" type="cylinder" size="0.15 0.002" pos="0 0 0.5" zaxis="1 0 0" mass="0.05"
              rgba="0.9 0.9 0.9 0.35"/>
        <site name="net_center" pos="0 0 0.5" size="0.02" rgba="0 1 0 1"/>
      </body>
      <body name="LF_HIP" pos="0.2999 0.104 0">
        <inertial pos="0.0567 0.0174 -0.0005" mass="2.781" fullinertia="0.0033 0.0049 0.0058 0 -0.0001 0.0001"/>
        <joint name="LF_HAA" axis="1 0 0" range="-0.72 0.49"/>
        <geom class="visual" type="cylinder" size="0.06 0.04" pos="0.03 0.04 0" zaxis="1 0 0"/>
        <body name="LF_THIGH" pos="0.0599 0.0838 0">
          <inertial pos="0 0.0308 -0.2457" mass="3.071" fullinertia="0.0299 0.0296 0.0049 0 -0.0001 0.0041"/>
          <joint name="LF_HFE" axis="0 1 0" range="-9.42 9.42"/>
          <!-- knee drive (URDF: cylinder r 0.06, 0.08 long, centred 0.07 m inboard of the KFE joint); a sphere of its radius collides far cheaper -->
          <geom name="LF_THIGH_knee" class="collision" type="sphere" size="0.06"
                pos="0 0.0303 -0.285"/>
          <geom name="LF_THIGH_link" class="collision" type="capsule" size="0.04"
                fromto="0 0.05 -0.03 0 0.08 -0.22"/>
          <body name="LF_SHANK" pos="0 0.1003 -0.285">
            <inertial pos="0.0613 0.0055 -0.0807" mass="0.588" fullinertia="0.0088 0.0102 0.0016 0.0001 0.0018 0"/>
            <joint name="LF_KFE" axis="0 1 0" range="-9.42 9.42"/>
            <geom name="LF_SHANK_link" class="collision" type="capsule" size="0.0175"
                  fromto="0 0 0 0.044 0.00655 -0.15775"/>
            <geom class="visual" type="capsule" size="0.0175"
                  fromto="0.044 0.00655 -0.15775 0.088 0.0131 -0.3155"/>
            <geom name="LF_FOOT" class="foot" type="sphere" size="0.03"
                  pos="0.088 0.0131 -0.3155"/>
            <site name="LF_FOOT" pos="0.088 0.0131 -0.3155" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="LH_HIP" pos="-0.2999 0.104 0">
        <inertial pos="-0.0567 0.0174 -0.0005" mass="2.781" fullinertia="0.0033 0.0049 0.0058 -0 0.0001 0.0001"/>
        <joint name="LH_HAA" axis="1 0 0" range="-0.72 0.49"/>
        <geom class="visual" type="cylinder" size="0.06 0.04" pos="-0.03 0.04 0" zaxis="1 0 0"/>
        <body name="LH_THIGH" pos="-0.0599 0.0838 0">
          <inertial pos="-0 0.0308 -0.2457" mass="3.071" fullinertia="0.0299 0.0296 0.0049 -0 0.0001 0.0041"/>
          <joint name="LH_HFE" axis="0 1 0" range="-9.42 9.42"/>
          <!-- knee drive (URDF: cylinder r 0.06, 0.08 long, centred 0.07 m inboard of the KFE joint); a sphere of its radius collides far cheaper -->
          <geom name="LH_THIGH_knee" class="collision" type="sphere" size="0.06"
                pos="-0 0.0303 -0.285"/>
          <geom name="LH_THIGH_link" class="collision" type="capsule" size="0.04"
                fromto="0 0.05 -0.03 0 0.08 -0.22"/>
          <body name="LH_SHANK" pos="-0 0.1003 -0.285">
            <inertial pos="-0.0613 0.0055 -0.0807" mass="0.588" fullinertia="0.0088 0.0102 0.0016 -0.0001 -0.0018 0"/>
            <joint name="LH_KFE" axis="0 1 0" range="-9.42 9.42"/>
            <geom name="LH_SHANK_link" class="collision" type="capsule" size="0.0175"
                  fromto="0 0 0 -0.044 0.00655 -0.15775"/>
            <geom class="visual" type="capsule" size="0.0175"
                  fromto="-0.044 0.00655 -0.15775 -0.088 0.0131 -0.3155"/>
            <geom name="LH_FOOT" class="foot" type="sphere" size="0.03"
                  pos="-0.088 0.0131 -0.3155"/>
            <site name="LH_FOOT" pos="-0.088 0.0131 -0.3155" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RF_HIP" pos="0.2999 -0.104 0">
        <inertial pos="0.0567 -0.0174 -0.0005" mass="2.781" fullinertia="0.0033 0.0049 0.0058 -0 -0.0001 -0.0001"/>
        <joint name="RF_HAA" axis="1 0 0" range="-0.49 0.72"/>
        <geom class="visual" type="cylinder" size="0.06 0.04" pos="0.03 -0.04 0" zaxis="1 0 0"/>
        <body name="RF_THIGH" pos="0.0599 -0.0838 0">
          <inertial pos="0 -0.0308 -0.2457" mass="3.071" fullinertia="0.0299 0.0296 0.0049 -0 -0.0001 -0.0041"/>
          <joint name="RF_HFE" axis="0 1 0" range="-9.42 9.42"/>
          <!-- knee drive (URDF: cylinder r 0.06, 0.08 long, centred 0.07 m inboard of the KFE joint); a sphere of its radius collides far cheaper -->
          <geom name="RF_THIGH_knee" class="collision" type="sphere" size="0.06"
                pos="0 -0.0303 -0.285"/>
          <geom name="RF_THIGH_link" class="collision" type="capsule" size="0.04"
                fromto="0 -0.05 -0.03 0 -0.08 -0.22"/>
          <body name="RF_SHANK" pos="0 -0.1003 -0.285">
            <inertial pos="0.0613 -0.0055 -0.0807" mass="0.588" fullinertia="0.0088 0.0102 0.0016 -0.0001 0.0018 -0"/>
            <joint name="RF_KFE" axis="0 1 0" range="-9.42 9.42"/>
            <geom name="RF_SHANK_link" class="collision" type="capsule" size="0.0175"
                  fromto="0 0 0 0.044 -0.00655 -0.15775"/>
            <geom class="visual" type="capsule" size="0.0175"
                  fromto="0.044 -0.00655 -0.15775 0.088 -0.0131 -0.3155"/>
            <geom name="RF_FOOT" class="foot" type="sphere" size="0.03"
                  pos="0.088 -0.0131 -0.3155"/>
            <site name="RF_FOOT" pos="0.088 -0.0131 -0.3155" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RH_HIP" pos="-0.2999 -0.104 0">
        <inertial pos="-0.0567 -0.0174 -0.0005" mass="2.781" fullinertia="0.0033 0.0049 0.0058 0 0.0001 -0.0001"/>
        <joint name="RH_HAA" axis="1 0 0" range="-0.49 0.72"/>
        <geom class="visual" type="cylinder" size="0.06 0.04" pos="-0.03 -0.04 0" zaxis="1 0 0"/>
        <body name="RH_THIGH" pos="-0.0599 -0.0838 0">
          <inertial pos="-0 -0.0308 -0.2457" mass="3.071" fullinertia="0.0299 0.0296 0.0049 0 0.0001 -0.0041"/>
          <joint name="RH_HFE" axis="0 1 0" range="-9.42 9.42"/>
          <!-- knee drive (URDF: cylinder r 0.06, 0.08 long, centred 0.07 m inboard of the KFE joint); a sphere of its radius collides far cheaper -->
          <geom name="RH_THIGH_knee" class="collision" type="sphere" size="0.06"
                pos="-0 -0.0303 -0.285"/>
          <geom name="RH_THIGH_link" class="collision" type="capsule" size="0.04"
                fromto="0 -0.05 -0.03 0 -0.08 -0.22"/>
          <body name="RH_SHANK" pos="-0 -0.1003 -0.285">
            <inertial pos="-0.0613 -0.0055 -0.0807" mass="0.588" fullinertia="0.0088 0.0102 0.0016 0.0001 -0.0018 -0"/>
            <joint name="RH_KFE" axis="0 1 0" range="-9.42 9.42"/>
            <geom name="RH_SHANK_link" class="collision" type="capsule" size="0.0175"
                  fromto="0 0 0 -0.044 -0.00655 -0.15775"/>
            <geom class="visual" type="capsule" size="0.0175"
                  fromto="-0.044 -0.00655 -0.15775 -0.088 -0.0131 -0.3155"/>
            <geom name="RH_FOOT" class="foot" type="sphere" size="0.03"
                  pos="-0.088 -0.0131 -0.3155"/>
            <site name="RH_FOOT" pos="-0.088 -0.0131 -0.3155" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
    <body name="target" mocap="true" pos="0 0 1.1">
      <geom type="sphere" size="0.03" contype="0" conaffinity="0" group="1" rgba="1 0 0 0.8"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="LF_HAA" joint="LF_HAA" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="LF_HFE" joint="LF_HFE" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="LF_KFE" joint="LF_KFE" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="LH_HAA" joint="LH_HAA" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="LH_HFE" joint="LH_HFE" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="LH_KFE" joint="LH_KFE" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="RF_HAA" joint="RF_HAA" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="RF_HFE" joint="RF_HFE" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="RF_KFE" joint="RF_KFE" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="RH_HAA" joint="RH_HAA" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="RH_HFE" joint="RH_HFE" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="RH_KFE" joint="RH_KFE" ctrlrange="-80 80" ctrllimited="true"/>
  </actuator>
</mujoco>
