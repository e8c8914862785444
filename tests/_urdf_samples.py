"""Small URDFs that tests share: a legal arm with a massless link between two joints, a skew arm."""

from __future__ import annotations

MASSLESS_LINK_ARM = """<robot name="massless_arm">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.2"/><mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="carriage"/>
  <link name="l2">
    <inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="l1"/><child link="carriage"/><origin xyz="0 0 0.4"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" effort="100" velocity="1"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="carriage"/><child link="l2"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="20" velocity="3"/>
  </joint>
</robot>
"""
"""Revolute ``shoulder``, prismatic ``slide`` (to the massless link ``carriage``), revolute
``wrist``: the slide's body has no inertia of its own, its joint still carries ``l2``."""

REVERSED_LIMITS_ARM = MASSLESS_LINK_ARM.replace(
    'lower="-0.1" upper="0.2"', 'lower="0.2" upper="-0.1"'
)
"""The same arm with the prismatic joint's limits swapped (lower > upper)."""

MISSPELT_INERTIAL_ARM = MASSLESS_LINK_ARM.replace(
    '<link name="carriage"/>',
    '<link name="carriage"><inertail><mass value="0.5"/>'
    '<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertail></link>',
)
"""The same arm whose carriage has a misspelt ``<inertail>`` (so it is massless)."""

SKEW_ARM = """<robot name="skew">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0.05 0.2"/><mass value="1.7"/>
    <inertia ixx="0.12" ixy="0.01" ixz="0.02" iyy="0.15" iyz="0.01" izz="0.2"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.02 0.1 0.1"/><mass value="1.1"/>
    <inertia ixx="0.04" ixy="0.002" ixz="0.001" iyy="0.05" iyz="0.003" izz="0.06"/>
  </inertial></link>
  <link name="c"><inertial><origin xyz="0.05 0.02 0.1"/><mass value="0.6"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.03" iyz="0.002" izz="0.02"/>
  </inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0.1 0.2" rpy="0.2 0.1 0"/><axis xyz="0.8 0 0.6"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 0.2 0.1" rpy="0.1 0.3 0"/><axis xyz="0 0.8 0.6"/>
    <limit lower="-0.5" upper="0.5" effort="10" velocity="1"/></joint>
  <joint name="j3" type="continuous"><parent link="b"/><child link="c"/>
    <origin xyz="0.2 0.1 0" rpy="0.3 0.2 0.1"/><axis xyz="0.64 0.6 0.48"/>
    <limit effort="10" velocity="5"/></joint>
</robot>"""
"""A revolute, a prismatic and a continuous joint about axes that are not x, y or z."""
