<mujoco model="rigkit_ragdoll">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" gravity="0 -9.81 0"/>
  <worldbody>
    <geom name="ground" type="plane" size="50 50 0.1" pos="0 0 0" zaxis="0 1 0" friction="0.9 0.005 0.0001"/>
    <body name="b0_hips" pos="0.0000000 0.4500000 -0.9999999" quat="-0.7071068 0.7071068 0.0000000 0.0000000">
      <freejoint name="root"/>
      <inertial pos="0.0000000 0.0500000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000" mass="9.202776" diaginertia="0.062210776 0.062210776 0.062210776"/>
      <geom type="capsule" size="0.13000001 0.000001" pos="0.0000000 0.0500000 0.0000000" quat="0.7071068 -0.7071068 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
      <body name="b1_spine" pos="-0.0000000 0.1200001 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
        <joint name="b1_spine_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-25 25" damping="0.62210774"/>
        <joint name="b1_spine_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-25 25" damping="0.62210774"/>
        <joint name="b1_spine_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-25 25" damping="0.62210774"/>
        <inertial pos="0.0000000 0.1000000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000" mass="11.4940405" diaginertia="0.09011328 0.090113275 0.09011328"/>
        <geom type="capsule" size="0.14 0.000001" pos="0.0000000 0.1000000 0.0000000" quat="0.7071068 -0.7071068 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
        <body name="b2_chest" pos="-0.0000000 0.2000000 -0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
          <joint name="b2_chest_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-25 25" damping="0.9011328"/>
          <joint name="b2_chest_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-25 25" damping="0.9011328"/>
          <joint name="b2_chest_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-25 25" damping="0.9011328"/>
          <inertial pos="0.0000000 0.0800000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000" mass="14.137169" diaginertia="0.12723453 0.12723453 0.12723453"/>
          <geom type="capsule" size="0.15 0.000001" pos="0.0000000 0.0800000 0.0000000" quat="0.7071068 -0.7071068 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
          <body name="b3_neck" pos="-0.0000000 0.2000000 -0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
            <joint name="b3_neck_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-40 40" damping="0.13036963"/>
            <joint name="b3_neck_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-45 45" damping="0.13036963"/>
            <joint name="b3_neck_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-40 40" damping="0.13036963"/>
            <inertial pos="0.0000000 0.0500001 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000" mass="3.6033406" diaginertia="0.013036963 0.013036962 0.013036963"/>
            <geom type="capsule" size="0.095105484 0.000001" pos="0.0000000 0.0500001 0.0000000" quat="0.7071068 -0.7071068 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b4_head" pos="-0.0000000 0.1000000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
              <joint name="b4_head_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-40 40" damping="0.13036963"/>
              <joint name="b4_head_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-45 45" damping="0.13036963"/>
              <joint name="b4_head_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-40 40" damping="0.13036963"/>
              <inertial pos="0.0000000 0.1400001 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000" mass="6.7020674" diaginertia="0.043647233 0.029321548 0.043647233"/>
              <geom type="capsule" size="0.1 0.040000044" pos="0.0000000 0.1400001 0.0000000" quat="0.7071068 -0.7071068 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
            </body>
          </body>
          <body name="b5_upper_arm_l" pos="0.2000000 0.1400000 -0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
            <joint name="b5_upper_arm_l_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-80 80" damping="0.11232501"/>
            <joint name="b5_upper_arm_l_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-60 60" damping="0.11232501"/>
            <joint name="b5_upper_arm_l_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-80 80" damping="0.11232501"/>
            <inertial pos="0.0000000 -0.1400000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="1.9373153" diaginertia="0.011232501 0.0022907446 0.011232501"/>
            <geom type="capsule" size="0.05 0.08999999" pos="0.0000000 -0.1400000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b6_forearm_l" pos="0.0000000 -0.2800000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
              <joint name="b6_forearm_l_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-75 75" damping="0.0646945"/>
              <joint name="b6_forearm_l_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-60 60" damping="0.0646945"/>
              <joint name="b6_forearm_l_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-75 75" damping="0.0646945"/>
              <inertial pos="0.0000000 -0.1250000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="1.3995795" diaginertia="0.0064694504 0.0013397795 0.0064694504"/>
              <geom type="capsule" size="0.045 0.08" pos="0.0000000 -0.1250000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
              <body name="b7_hand_l" pos="0.0000000 -0.2500000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
                <joint name="b7_hand_l_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-45 45" damping="0.006893675"/>
                <joint name="b7_hand_l_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-30 30" damping="0.006893675"/>
                <joint name="b7_hand_l_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-45 45" damping="0.006893675"/>
                <inertial pos="0.0000000 -0.0675000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="0.49056527" diaginertia="0.0006893675 0.000316716 0.0006893675"/>
                <geom type="capsule" size="0.037699904 0.02980012" pos="0.0000000 -0.0675000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
              </body>
            </body>
          </body>
          <body name="b8_upper_arm_r" pos="-0.2000000 0.1400000 -0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
            <joint name="b8_upper_arm_r_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-80 80" damping="0.11232501"/>
            <joint name="b8_upper_arm_r_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-60 60" damping="0.11232501"/>
            <joint name="b8_upper_arm_r_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-80 80" damping="0.11232501"/>
            <inertial pos="0.0000000 -0.1400000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="1.9373153" diaginertia="0.011232501 0.0022907446 0.011232501"/>
            <geom type="capsule" size="0.05 0.08999999" pos="0.0000000 -0.1400000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b9_forearm_r" pos="0.0000000 -0.2800000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
              <joint name="b9_forearm_r_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-75 75" damping="0.0646945"/>
              <joint name="b9_forearm_r_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-60 60" damping="0.0646945"/>
              <joint name="b9_forearm_r_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-75 75" damping="0.0646945"/>
              <inertial pos="0.0000000 -0.1250000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="1.3995795" diaginertia="0.0064694504 0.0013397795 0.0064694504"/>
              <geom type="capsule" size="0.045 0.08" pos="0.0000000 -0.1250000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
              <body name="b10_hand_r" pos="0.0000000 -0.2500000 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
                <joint name="b10_hand_r_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-45 45" damping="0.006893675"/>
                <joint name="b10_hand_r_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-30 30" damping="0.006893675"/>
                <joint name="b10_hand_r_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-45 45" damping="0.006893675"/>
                <inertial pos="0.0000000 -0.0675000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="0.49056527" diaginertia="0.0006893675 0.000316716 0.0006893675"/>
                <geom type="capsule" size="0.037699904 0.02980012" pos="0.0000000 -0.0675000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="b11_thigh_l" pos="0.1000000 -0.0400000 -0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
        <joint name="b11_thigh_l_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-70 70" damping="0.62210774"/>
        <joint name="b11_thigh_l_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-40 40" damping="0.62210774"/>
        <joint name="b11_thigh_l_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-70 70" damping="0.62210774"/>
        <inertial pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="5.7470207" diaginertia="0.07497708 0.013376191 0.07497708"/>
        <geom type="capsule" size="0.07 0.14000002" pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
        <body name="b12_shin_l" pos="0.0000000 -0.4200001 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
          <joint name="b12_shin_l_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-75 75" damping="0.47863108"/>
          <joint name="b12_shin_l_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-20 20" damping="0.47863108"/>
          <joint name="b12_shin_l_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-75 75" damping="0.47863108"/>
          <inertial pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="3.6429386" diaginertia="0.047863107 0.005299129 0.047863107"/>
          <geom type="capsule" size="0.055 0.155" pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
          <body name="b13_foot_l" pos="0.0000000 -0.4200001 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
            <joint name="b13_foot_l_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-35 35" damping="0.009676796"/>
            <joint name="b13_foot_l_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-20 20" damping="0.009676796"/>
            <joint name="b13_foot_l_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-35 35" damping="0.009676796"/>
            <inertial pos="0.0000000 -0.0300000 0.0600000" quat="0.5257311 0.8506508 0.0000000 0.0000000" mass="0.6626634" diaginertia="0.0009676796 0.00059365184 0.0009676796"/>
            <geom type="capsule" size="0.045000006 0.022082034" pos="0.0000000 -0.0300000 0.0600000" quat="0.9732491 0.2297529 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b14_toe_l" pos="0.0000000 -0.0600000 0.1200000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
              <joint name="b14_toe_l_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-30 30" damping="0.0030917989"/>
              <joint name="b14_toe_l_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-20 20" damping="0.0030917989"/>
              <joint name="b14_toe_l_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-30 30" damping="0.0030917989"/>
              <inertial pos="0.0000000 -0.0198254 0.0396507" quat="0.5257311 0.8506508 0.0000000 0.0000000" mass="0.38170353" diaginertia="0.00030917986 0.0003091799 0.00030917986"/>
              <geom type="capsule" size="0.045 0.000001" pos="0.0000000 -0.0198254 0.0396507" quat="0.9732491 0.2297529 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
            </body>
          </body>
        </body>
      </body>
      <body name="b15_thigh_r" pos="-0.1000000 -0.0400000 -0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
        <joint name="b15_thigh_r_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-70 70" damping="0.62210774"/>
        <joint name="b15_thigh_r_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-40 40" damping="0.62210774"/>
        <joint name="b15_thigh_r_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-70 70" damping="0.62210774"/>
        <inertial pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="5.7470217" diaginertia="0.074977085 0.013376195 0.074977085"/>
        <geom type="capsule" size="0.07000001 0.14" pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
        <body name="b16_shin_r" pos="0.0000000 -0.4200001 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
          <joint name="b16_shin_r_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-75 75" damping="0.47863108"/>
          <joint name="b16_shin_r_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-20 20" damping="0.47863108"/>
          <joint name="b16_shin_r_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-75 75" damping="0.47863108"/>
          <inertial pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.0000000 -1.0000000" mass="3.6429386" diaginertia="0.047863107 0.005299129 0.047863107"/>
          <geom type="capsule" size="0.055 0.155" pos="0.0000000 -0.2100000 0.0000000" quat="-0.0000000 0.0000000 0.7071068 -0.7071068" mass="0" friction="0.9 0.005 0.0001"/>
          <body name="b17_foot_r" pos="0.0000000 -0.4200001 0.0000000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
            <joint name="b17_foot_r_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-35 35" damping="0.009676796"/>
            <joint name="b17_foot_r_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-20 20" damping="0.009676796"/>
            <joint name="b17_foot_r_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-35 35" damping="0.009676796"/>
            <inertial pos="0.0000000 -0.0300000 0.0600000" quat="0.5257311 0.8506508 0.0000000 0.0000000" mass="0.6626634" diaginertia="0.0009676796 0.00059365184 0.0009676796"/>
            <geom type="capsule" size="0.045000006 0.022082034" pos="0.0000000 -0.0300000 0.0600000" quat="0.9732491 0.2297529 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b18_toe_r" pos="0.0000000 -0.0600000 0.1200000" quat="1.0000000 0.0000000 0.0000000 0.0000000">
              <joint name="b18_toe_r_x" type="hinge" pos="0 0 0" axis="1.0000000 0.0000000 0.0000000" range="-30 30" damping="0.0030917989"/>
              <joint name="b18_toe_r_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000000" range="-20 20" damping="0.0030917989"/>
              <joint name="b18_toe_r_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000000" range="-30 30" damping="0.0030917989"/>
              <inertial pos="0.0000000 -0.0198254 0.0396507" quat="0.5257311 0.8506508 0.0000000 0.0000000" mass="0.38170353" diaginertia="0.00030917986 0.0003091799 0.00030917986"/>
              <geom type="capsule" size="0.045 0.000001" pos="0.0000000 -0.0198254 0.0396507" quat="0.9732491 0.2297529 0.0000000 0.0000000" mass="0" friction="0.9 0.005 0.0001"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="b0_hips" body2="b1_spine"/>
    <exclude body1="b0_hips" body2="b2_chest"/>
    <exclude body1="b0_hips" body2="b11_thigh_l"/>
    <exclude body1="b0_hips" body2="b12_shin_l"/>
    <exclude body1="b0_hips" body2="b15_thigh_r"/>
    <exclude body1="b0_hips" body2="b16_shin_r"/>
    <exclude body1="b1_spine" body2="b2_chest"/>
    <exclude body1="b1_spine" body2="b3_neck"/>
    <exclude body1="b1_spine" body2="b5_upper_arm_l"/>
    <exclude body1="b1_spine" body2="b8_upper_arm_r"/>
    <exclude body1="b1_spine" body2="b11_thigh_l"/>
    <exclude body1="b1_spine" body2="b15_thigh_r"/>
    <exclude body1="b2_chest" body2="b3_neck"/>
    <exclude body1="b2_chest" body2="b4_head"/>
    <exclude body1="b2_chest" body2="b5_upper_arm_l"/>
    <exclude body1="b2_chest" body2="b6_forearm_l"/>
    <exclude body1="b2_chest" body2="b8_upper_arm_r"/>
    <exclude body1="b2_chest" body2="b9_forearm_r"/>
    <exclude body1="b3_neck" body2="b4_head"/>
    <exclude body1="b3_neck" body2="b5_upper_arm_l"/>
    <exclude body1="b3_neck" body2="b8_upper_arm_r"/>
    <exclude body1="b5_upper_arm_l" body2="b6_forearm_l"/>
    <exclude body1="b5_upper_arm_l" body2="b7_hand_l"/>
    <exclude body1="b5_upper_arm_l" body2="b8_upper_arm_r"/>
    <exclude body1="b6_forearm_l" body2="b7_hand_l"/>
    <exclude body1="b7_hand_l" body2="b11_thigh_l"/>
    <exclude body1="b8_upper_arm_r" body2="b9_forearm_r"/>
    <exclude body1="b8_upper_arm_r" body2="b10_hand_r"/>
    <exclude body1="b9_forearm_r" body2="b10_hand_r"/>
    <exclude body1="b10_hand_r" body2="b15_thigh_r"/>
    <exclude body1="b11_thigh_l" body2="b12_shin_l"/>
    <exclude body1="b11_thigh_l" body2="b13_foot_l"/>
    <exclude body1="b11_thigh_l" body2="b15_thigh_r"/>
    <exclude body1="b12_shin_l" body2="b13_foot_l"/>
    <exclude body1="b12_shin_l" body2="b14_toe_l"/>
    <exclude body1="b13_foot_l" body2="b14_toe_l"/>
    <exclude body1="b15_thigh_r" body2="b16_shin_r"/>
    <exclude body1="b15_thigh_r" body2="b17_foot_r"/>
    <exclude body1="b16_shin_r" body2="b17_foot_r"/>
    <exclude body1="b16_shin_r" body2="b18_toe_r"/>
    <exclude body1="b17_foot_r" body2="b18_toe_r"/>
  </contact>
</mujoco>
