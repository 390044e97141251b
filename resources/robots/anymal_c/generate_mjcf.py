"""Writes resources/robots/anymal_c/anymal_c.xml from the facts in resources/robots/anymal_c/README.md.

The four legs are mirror images of the left-front leg, so the MJCF is generated rather than typed
twice four times: mirroring flips the sign of x (hind legs) and/or y (right legs) of every
position, and the matching products of inertia.  Run: python resources/robots/anymal_c/generate_mjcf.py
"""

from __future__ import annotations

from pathlib import Path

OUT = Path(__file__).resolve().parent / "anymal_c.xml"

# Left-front leg, base-frame axes, zero configuration (REFERENCE.md section 3).
HAA_ANCHOR = (0.2999, 0.104, 0.0)
HFE_FROM_HAA = (0.0599, 0.0838, 0.0)
KFE_FROM_HFE = (0.0, 0.1003, -0.285)
FOOT_FROM_KFE = (0.088, 0.0131, -0.3155)   # foot sphere centre (base z -0.6005)
FOOT_RADIUS = 0.03
# (mass, com from joint anchor, (ixx, iyy, izz, ixy, ixz, iyz))
HIP = (2.781, (0.0567, 0.0174, -0.0005), (0.0033, 0.0049, 0.0058, 0.0000, -0.0001, 0.0001))
THIGH = (3.071, (0.0, 0.0308, -0.2457), (0.0299, 0.0296, 0.0049, 0.0000, -0.0001, 0.0041))
SHANK = (0.588, (0.0613, 0.0055, -0.0807), (0.0088, 0.0102, 0.0016, 0.0001, 0.0018, 0.0000))
BASE = (26.373, (-0.0178, -0.0002, 0.0085), (0.2167, 1.7852, 1.8337, 0.0092, 0.0589, -0.0002))
HAA_RANGE_LEFT = (-0.72, 0.49)
LEGS = {"LF": (1, 1), "LH": (-1, 1), "RF": (1, -1), "RH": (-1, -1)}  # actuator order
# Collision geoms: robot geoms are contype 2 / conaffinity 1, the terrain contype 1 / conaffinity 2,
# so the robot touches only the ground (no self-collision), and the net touches nothing.
ROBOT = 'contype="2" conaffinity="1"'
VISUAL = 'contype="0" conaffinity="0" group="1"'


def fmt(*v: float) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def mirror(p, sx, sy):
    return (sx * p[0], sy * p[1], p[2])


def mirror_inertia(i, sx, sy):
    ixx, iyy, izz, ixy, ixz, iyz = i
    return (ixx, iyy, izz, sx * sy * ixy, sx * ixz, sy * iyz)


def inertial(body, sx, sy) -> str:
    mass, com, inertia = body
    return (f'<inertial pos="{fmt(*mirror(com, sx, sy))}" mass="{mass}" '
            f'fullinertia="{fmt(*mirror_inertia(inertia, sx, sy))}"/>')


def leg(name: str, sx: int, sy: int) -> str:
    lo, hi = HAA_RANGE_LEFT if sy > 0 else (-HAA_RANGE_LEFT[1], -HAA_RANGE_LEFT[0])
    shank_mid = tuple(0.5 * c for c in FOOT_FROM_KFE)
    return f"""
      <body name="{name}_HIP" pos="{fmt(*mirror(HAA_ANCHOR, sx, sy))}">
        {inertial(HIP, sx, sy)}
        <joint name="{name}_HAA" axis="1 0 0" range="{fmt(lo, hi)}"/>
        <geom class="visual" type="cylinder" size="0.06 0.04" pos="{fmt(0.03 * sx, 0.04 * sy, 0)}" zaxis="1 0 0"/>
        <body name="{name}_THIGH" pos="{fmt(*mirror(HFE_FROM_HAA, sx, sy))}">
          {inertial(THIGH, sx, sy)}
          <joint name="{name}_HFE" axis="0 1 0" range="-9.42 9.42"/>
          <!-- knee drive (URDF: cylinder r 0.06, 0.08 long); a sphere of its radius collides far cheaper -->
          <geom name="{name}_THIGH_knee" class="collision" type="sphere" size="0.06"
                pos="{fmt(*mirror(KFE_FROM_HFE, sx, sy))}"/>
          <geom name="{name}_THIGH_link" class="collision" type="capsule" size="0.04"
                fromto="{fmt(0, 0.05 * sy, -0.03, 0, 0.08 * sy, -0.22)}"/>
          <body name="{name}_SHANK" pos="{fmt(*mirror(KFE_FROM_HFE, sx, sy))}">
            {inertial(SHANK, sx, sy)}
            <joint name="{name}_KFE" axis="0 1 0" range="-9.42 9.42"/>
            <geom name="{name}_SHANK_link" class="collision" type="capsule" size="0.0175"
                  fromto="{fmt(0, 0, 0, *mirror(shank_mid, sx, sy))}"/>
            <geom class="visual" type="capsule" size="0.0175"
                  fromto="{fmt(*mirror(shank_mid, sx, sy), *mirror(FOOT_FROM_KFE, sx, sy))}"/>
            <geom name="{name}_FOOT" class="foot" type="sphere" size="{FOOT_RADIUS}"
                  pos="{fmt(*mirror(FOOT_FROM_KFE, sx, sy))}"/>
            <site name="{name}_FOOT" pos="{fmt(*mirror(FOOT_FROM_KFE, sx, sy))}" size="0.01"/>
          </body>
        </body>
      </body>"""


def net() -> str:
    """Landing net: 0.3 m ring facing forward (normal along base x), centre 0.5 m above the base."""
    ring = []
    n = 16
    import math
    for k in range(n):
        a0, a1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        p0 = (0.0, 0.15 * math.cos(a0), 0.5 + 0.15 * math.sin(a0))
        p1 = (0.0, 0.15 * math.cos(a1), 0.5 + 0.15 * math.sin(a1))
        ring.append(f'<geom class="net" type="capsule" size="0.008" fromto="{fmt(*p0, *p1)}" mass="0.02"/>')
    ring_xml = "\n        ".join(ring)
    return f"""
      <body name="NET" pos="0 0 0">
        <geom class="net" type="capsule" size="0.012" fromto="0 0 0.1 0 0 0.35" mass="0.25"/>
        {ring_xml}
        <geom class="net" type="cylinder" size="0.15 0.002" pos="0 0 0.5" zaxis="1 0 0" mass="0.05"
              rgba="0.9 0.9 0.9 0.35"/>
        <site name="net_center" pos="0 0 0.5" size="0.02" rgba="0 1 0 1"/>
      </body>"""


def model() -> str:
    legs = "".join(leg(name, sx, sy) for name, (sx, sy) in LEGS.items())
    motors = "\n    ".join(
        f'<motor name="{leg}_{j}" joint="{leg}_{j}" ctrlrange="-80 80" ctrllimited="true"/>'
        for leg in LEGS for j in ("HAA", "HFE", "KFE"))
    return f"""<!-- ANYmal C with a landing net, written by generate_mjcf.py from the facts in
     README.md beside this file (URDF masses, inertias, joint placements and limits). Do not edit
     by hand: change the generator and run it again. -->
<mujoco model="anymal_c_catch">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="10" ls_iterations="20" cone="pyramidal"/>
  <default>
    <joint damping="0.0" armature="0.01" frictionloss="0.0"/>
    <geom friction="1.0 0.005 0.0001" solref="0.005 1" condim="3"/>
    <default class="collision">
      <geom {ROBOT} group="3" rgba="0.8 0.3 0.1 1" density="0"/>
    </default>
    <default class="foot">
      <geom {ROBOT} group="3" rgba="0.1 0.1 0.1 1" density="0"/>
    </default>
    <default class="visual">
      <geom {VISUAL} density="0" rgba="0.25 0.25 0.25 1"/>
    </default>
    <default class="net">
      <geom {VISUAL} rgba="0.1 0.6 0.2 1"/>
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
      {inertial(BASE, 1, 1)}
      <geom name="base_collision" class="collision" type="box" size="0.375 0.1 0.1" rgba="0.85 0.85 0.85 1"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <!-- looks along base +x pitched up 20 deg (towards throws arriving at net height) -->
      <camera name="event_camera" pos="0.41 0 0.06" xyaxes="0 -1 0 -0.34202 0 0.93969" fovy="73.74"/>
      <site name="event_camera" pos="0.41 0 0.06" size="0.015" rgba="0 0 1 1"/>
      {net()}{legs}
    </body>
    <body name="target" mocap="true" pos="0 0 1.1">
      <geom type="sphere" size="0.03" {VISUAL} rgba="1 0 0 0.8"/>
    </body>
  </worldbody>
  <actuator>
    {motors}
  </actuator>
</mujoco>
"""


if __name__ == "__main__":
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(model())
    print(f"wrote {OUT}")
