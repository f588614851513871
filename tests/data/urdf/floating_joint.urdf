<?xml version="1.0"?>
<!-- Model loader test: DEFECT joint "float_joint" is floating (unsupported); everything else is valid. -->
<robot name="floating_joint">
  <link name="base"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>
  <link name="body"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>
  <joint name="float_joint" type="floating">
    <parent link="base"/><child link="body"/><origin xyz="0 0 0.5" rpy="0 0 0"/>
  </joint>
</robot>
