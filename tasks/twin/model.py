"""The MJCF of the simulated myCobot 280 twin (tasks/mycobot/README.md, "Simulated twins").

Not the vendor's meshes: a 6-DoF chain of primitive capsules with the myCobot 280's published
link lengths (approximate: base to shoulder 131.56 mm, upper arm 110.4 mm, forearm 96 mm, wrist
offsets 63.4 mm (sideways, along the wrist-pitch axis) and 75.05 mm, flange 45.6 mm), joint limits as pymycobot's (`angles_min/max`),
gravity-compensated links with stiff joint position servos (the vendor's servo loop), and a
two-finger parallel gripper (slide joints, 0-34 mm opening) whose grip site sits between the
finger pads. A wrist camera looks along the tool axis. The table top is at z = 0.
"""

from __future__ import annotations

JOINT_LIMITS_DEG = ((-168, 168), (-140, 140), (-150, 150), (-150, 150), (-155, 160), (-180, 180))
FINGER_OPEN = 0.017  # m, each finger's travel from the centre: 34 mm opening
TABLE_FRICTION = "1.0 0.005 0.0001"


def build_mjcf(items: list[tuple[str, tuple[float, float, float, float], float]], scene: str = "") -> str:
    """The model with free-jointed cubes, (name, rgba, half size) per item, and `scene`: static
    world-body XML (e.g. a shelf)."""
    lim = [f"{lo} {hi}" for lo, hi in JOINT_LIMITS_DEG]
    bodies = "\n".join(
        f"""    <body name="{name}" pos="0 0 {half}">
      <freejoint name="{name}_free"/>
      <geom name="{name}" type="box" size="{half} {half} {half}" rgba="{r} {g} {b} {a}" mass="0.03" friction="1.5 0.01 0.001" condim="4"/>
    </body>"""
        for name, (r, g, b, a), half in items
    )
    return f"""<mujoco model="mycobot280_twin">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <default>
    <joint damping="2" armature="0.01"/>
    <geom friction="{TABLE_FRICTION}" solref="0.004 1"/>
    <position kp="300" forcerange="-30 30"/>
    <default class="link"><geom type="capsule" size="0.022" rgba="0.9 0.9 0.92 1" contype="0" conaffinity="0" mass="0.15"/></default>
  </default>
  <visual><global offwidth="256" offheight="256"/></visual>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1"/>
    <geom name="table" type="plane" size="0.6 0.6 0.01" rgba="0.55 0.45 0.35 1"/>
    <body name="base" pos="0 0 0">
      <geom type="cylinder" size="0.045 0.065" pos="0 0 0.065" rgba="0.2 0.2 0.2 1" contype="0" conaffinity="0"/>
      <body name="link1" pos="0 0 0.13156" gravcomp="1">
        <joint name="joint1" axis="0 0 1" range="{lim[0]}"/>
        <geom class="link" fromto="0 0 -0.03 0 0 0.0"/>
        <body name="link2" pos="0 0 0" gravcomp="1">
          <joint name="joint2" axis="0 1 0" range="{lim[1]}"/>
          <geom class="link" fromto="0 0 0 0 0 0.1104"/>
          <body name="link3" pos="0 0 0.1104" gravcomp="1">
            <joint name="joint3" axis="0 1 0" range="{lim[2]}"/>
            <geom class="link" fromto="0 0 0 0 0 0.096"/>
            <body name="link4" pos="0 0 0.096" gravcomp="1">
              <joint name="joint4" axis="0 1 0" range="{lim[3]}"/>
              <geom class="link" fromto="0 0 0 0 0.0634 0" size="0.02"/>
              <body name="link5" pos="0 0.0634 0" gravcomp="1">
                <joint name="joint5" axis="1 0 0" range="{lim[4]}"/>
                <geom class="link" fromto="0 0 0 0 0 0.07505" size="0.02"/>
                <body name="link6" pos="0 0 0.07505" gravcomp="1">
                  <joint name="joint6" axis="0 0 1" range="{lim[5]}"/>
                  <geom class="link" fromto="0 0 0 0 0 0.0456" size="0.018"/>
                  <body name="gripper" pos="0 0 0.0456" gravcomp="1">
                    <geom type="box" size="0.03 0.012 0.01" pos="0 0 0.01" rgba="0.15 0.15 0.15 1" mass="0.05"/>
                    <camera name="wrist" pos="0 0.03 0.0" xyaxes="1 0 0 0 -1 0" fovy="70"/>
                    <body name="finger_left" pos="0 0 0.02" gravcomp="1">
                      <joint name="finger_left" type="slide" axis="1 0 0" range="0 {FINGER_OPEN}" damping="5"/>
                      <geom name="pad_left" type="box" size="0.004 0.01 0.022" pos="0.004 0 0.022" rgba="0.1 0.1 0.1 1" mass="0.02" friction="1.5 0.01 0.001" condim="4"/>
                    </body>
                    <body name="finger_right" pos="0 0 0.02" gravcomp="1">
                      <joint name="finger_right" type="slide" axis="-1 0 0" range="0 {FINGER_OPEN}" damping="5"/>
                      <geom name="pad_right" type="box" size="0.004 0.01 0.022" pos="-0.004 0 0.022" rgba="0.1 0.1 0.1 1" mass="0.02" friction="1.5 0.01 0.001" condim="4"/>
                    </body>
                    <site name="grip" pos="0 0 0.052" size="0.004"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
{scene}
{bodies}
  </worldbody>
  <contact><exclude body1="finger_left" body2="finger_right"/></contact>
  <actuator>
    <position name="a1" joint="joint1"/>
    <position name="a2" joint="joint2"/>
    <position name="a3" joint="joint3"/>
    <position name="a4" joint="joint4"/>
    <position name="a5" joint="joint5"/>
    <position name="a6" joint="joint6"/>
    <position name="grip_left" joint="finger_left" kp="200" forcerange="-8 8"/>
    <position name="grip_right" joint="finger_right" kp="200" forcerange="-8 8"/>
  </actuator>
</mujoco>
"""
