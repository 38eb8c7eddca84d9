<mujoco model="rigkit_ragdoll">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" gravity="0 -9.81 0"/>
  <worldbody>
    <geom name="ground" type="plane" size="50 50 0.1" pos="0 0 0" zaxis="0 1 0" friction="0.9 0.005 0.0001"/>
    <body name="b0_Skeleton_torso_joint_1" pos="0.0049998 0.4495740 -0.6789999" quat="-0.0267311 0.7066013 0.7066014 0.0267311">
      <freejoint name="root"/>
      <inertial pos="0.0651109 -0.0000149 0.0222382" quat="-0.1157664 -0.6976199 -0.6974882 -0.1159085" mass="10.4129505" diaginertia="0.0764347 0.076434694 0.0764347"/>
      <geom type="capsule" size="0.1354654 0.000001" pos="0.0651109 -0.0000149 0.0222382" quat="-0.5751510 -0.4114325 -0.4112390 -0.5751584" mass="0" friction="0.9 0.005 0.0001"/>
      <body name="b1_leg_joint_R_1" pos="0.0285572 -0.0680391 -0.0629587" quat="-0.7239722 0.0000000 -0.6898292 -0.0000000">
        <joint name="b1_leg_joint_R_1_x" type="hinge" pos="0 0 0" axis="1.0000002 -0.0000001 -0.0000001" range="-75 75" damping="0.18554308"/>
        <joint name="b1_leg_joint_R_1_y" type="hinge" pos="0 0 0" axis="0.0000001 1.0000002 0.0000001" range="-20 20" damping="0.18554308"/>
        <joint name="b1_leg_joint_R_1_z" type="hinge" pos="0 0 0" axis="0.0000001 -0.0000001 1.0000002" range="-75 75" damping="0.18554308"/>
        <inertial pos="0.1304454 -0.0045130 0.0258355" quat="-0.0699613 0.6876550 0.6914812 0.2099759" mass="3.4317667" diaginertia="0.018554308 0.00782178 0.018554308"/>
        <geom type="capsule" size="0.070620514 0.06243529" pos="0.1304454 -0.0045130 0.0258355" quat="0.4367754 0.5357156 0.3404757 0.6374264" mass="0" friction="0.9 0.005 0.0001"/>
        <body name="b2_leg_joint_R_2" pos="0.2608908 -0.0090261 0.0516709" quat="0.9955615 0.0000000 0.0941138 0.0000000">
          <joint name="b2_leg_joint_R_2_x" type="hinge" pos="0 0 0" axis="1.0000002 -0.0000001 -0.0000000" range="-75 75" damping="0.09744793"/>
          <joint name="b2_leg_joint_R_2_y" type="hinge" pos="0 0 0" axis="0.0000001 1.0000002 -0.0000000" range="-20 20" damping="0.09744793"/>
          <joint name="b2_leg_joint_R_2_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000002" range="-75 75" damping="0.09744793"/>
          <inertial pos="0.1377302 -0.0007159 -0.0070524" quat="0.0044128 -0.7082250 -0.7052554 0.0318225" mass="1.7321773" diaginertia="0.009744793 0.0018544323 0.009744793"/>
          <geom type="capsule" size="0.047522444 0.09039004" pos="0.1377302 -0.0007159 -0.0070524" quat="-0.4976704 -0.5039111 -0.5211928 -0.4761890" mass="0" friction="0.9 0.005 0.0001"/>
          <body name="b3_leg_joint_R_3" pos="0.2754604 -0.0014317 -0.0141049" quat="0.4989326 0.0000001 0.8666407 0.0000000">
            <joint name="b3_leg_joint_R_3_x" type="hinge" pos="0 0 0" axis="1.0000000 -0.0000000 0.0000001" range="-75 75" damping="0.078085676"/>
            <joint name="b3_leg_joint_R_3_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000000 0.0000001" range="-20 20" damping="0.078085676"/>
            <joint name="b3_leg_joint_R_3_z" type="hinge" pos="0 0 0" axis="-0.0000001 -0.0000001 1.0000000" range="-75 75" damping="0.078085676"/>
            <inertial pos="-0.0334098 -0.0005361 0.0131757" quat="0.6848673 0.1103005 0.1532764 0.7037734" mass="2.649368" diaginertia="0.007808568 0.0078085675 0.007808568"/>
            <geom type="capsule" size="0.08583898 0.000001" pos="-0.0334098 -0.0005361 0.0131757" quat="0.5622685 -0.4062800 -0.3892602 0.6060258" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b4_leg_joint_R_5" pos="-0.0668197 -0.0010723 0.0263513" quat="0.9450539 -0.0000000 -0.3269147 -0.0000000">
              <joint name="b4_leg_joint_R_5_x" type="hinge" pos="0 0 0" axis="1.0000002 0.0000000 0.0000001" range="-75 75" damping="0.078085676"/>
              <joint name="b4_leg_joint_R_5_y" type="hinge" pos="0 0 0" axis="-0.0000000 1.0000002 -0.0000001" range="-20 20" damping="0.078085676"/>
              <joint name="b4_leg_joint_R_5_z" type="hinge" pos="0 0 0" axis="-0.0000001 0.0000001 1.0000002" range="-75 75" damping="0.078085676"/>
              <inertial pos="-0.0206042 -0.0006094 0.0352398" quat="0.5971281 0.3343138 0.3687476 0.6290450" mass="4.548762" diaginertia="0.019223075 0.019223077 0.019223075"/>
              <geom type="capsule" size="0.10278621 0.000001" pos="-0.0206042 -0.0006094 0.0352398" quat="0.6586289 -0.1858377 -0.1840580 0.7055459" mass="0" friction="0.9 0.005 0.0001"/>
            </body>
          </body>
        </body>
      </body>
      <body name="b5_leg_joint_L_1" pos="0.0285200 0.0680395 -0.0629594" quat="0.9458399 -0.0000000 0.3246335 0.0000001">
        <joint name="b5_leg_joint_L_1_x" type="hinge" pos="0 0 0" axis="1.0000002 -0.0000002 -0.0000000" range="-75 75" damping="0.18252689"/>
        <joint name="b5_leg_joint_L_1_y" type="hinge" pos="0 0 0" axis="0.0000002 1.0000002 0.0000001" range="-20 20" damping="0.18252689"/>
        <joint name="b5_leg_joint_L_1_z" type="hinge" pos="0 0 0" axis="-0.0000000 -0.0000001 1.0000002" range="-75 75" damping="0.18252689"/>
        <inertial pos="0.1045820 0.0045278 -0.0821348" quat="0.0957973 -0.5988789 -0.7126271 0.3526042" mass="3.3808913" diaginertia="0.01825269 0.0075851814 0.01825269"/>
        <geom type="capsule" size="0.07003223 0.06302417" pos="0.1045820 0.0045278 -0.0821348" quat="-0.3557324 -0.4912102 -0.7532322 -0.2545747" mass="0" friction="0.9 0.005 0.0001"/>
        <body name="b6_leg_joint_L_2" pos="0.2091639 0.0090555 -0.1642695" quat="-0.8483493 -0.0000001 -0.5294370 0.0000000">
          <joint name="b6_leg_joint_L_2_x" type="hinge" pos="0 0 0" axis="1.0000002 -0.0000000 0.0000000" range="-75 75" damping="0.09785606"/>
          <joint name="b6_leg_joint_L_2_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000002 -0.0000001" range="-20 20" damping="0.09785606"/>
          <joint name="b6_leg_joint_L_2_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000001 1.0000002" range="-75 75" damping="0.09785606"/>
          <inertial pos="0.1378951 0.0006986 0.0020612" quat="0.0080701 -0.7050691 -0.7088496 -0.0185693" mass="1.7394412" diaginertia="0.009785606 0.001870306 0.009785606"/>
          <geom type="capsule" size="0.047628954 0.09028332" pos="0.1378951 0.0006986 0.0020612" quat="-0.4928527 -0.5042655 -0.4881019 -0.5143629" mass="0" friction="0.9 0.005 0.0001"/>
          <body name="b7_leg_joint_L_3" pos="0.2757902 0.0013973 0.0041225" quat="0.5460315 0.0000000 0.8377647 -0.0000001">
            <joint name="b7_leg_joint_L_3_x" type="hinge" pos="0 0 0" axis="1.0000002 0.0000002 -0.0000000" range="-75 75" damping="0.07787228"/>
            <joint name="b7_leg_joint_L_3_y" type="hinge" pos="0 0 0" axis="-0.0000002 1.0000002 -0.0000002" range="-20 20" damping="0.07787228"/>
            <joint name="b7_leg_joint_L_3_z" type="hinge" pos="0 0 0" axis="-0.0000000 0.0000002 1.0000002" range="-75 75" damping="0.07787228"/>
            <inertial pos="-0.0327919 0.0005453 0.0146457" quat="0.7013094 0.1687997 0.1255246 0.6811134" mass="2.6450212" diaginertia="0.007787227 0.0077872276 0.007787227"/>
            <geom type="capsule" size="0.08579201 0.000001" pos="-0.0327919 0.0005453 0.0146457" quat="0.6152601 -0.3765412 -0.3928606 0.5703792" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b8_leg_joint_L_5" pos="-0.0655838 0.0010906 0.0292915" quat="0.9497380 -0.0000001 -0.3130459 0.0000001">
              <joint name="b8_leg_joint_L_5_x" type="hinge" pos="0 0 0" axis="1.0000000 -0.0000003 -0.0000001" range="-75 75" damping="0.07787228"/>
              <joint name="b8_leg_joint_L_5_y" type="hinge" pos="0 0 0" axis="0.0000003 1.0000000 0.0000000" range="-20 20" damping="0.07787228"/>
              <joint name="b8_leg_joint_L_5_z" type="hinge" pos="0 0 0" axis="0.0000001 -0.0000000 1.0000000" range="-75 75" damping="0.07787228"/>
              <inertial pos="-0.0200373 0.0006189 0.0354917" quat="0.6267653 0.3735352 0.3387575 0.5940372" mass="4.6140614" diaginertia="0.019685201 0.019685201 0.019685201"/>
              <geom type="capsule" size="0.103275724 0.000001" pos="-0.0200373 0.0006189 0.0354917" quat="0.7073193 -0.1790607 -0.1805100 0.6595854" mass="0" friction="0.9 0.005 0.0001"/>
            </body>
          </body>
        </body>
      </body>
      <body name="b9_Skeleton_torso_joint_2" pos="0.0000134 -0.0000134 0.1454169" quat="0.7535448 -0.0000000 0.6573965 0.0000000">
        <joint name="b9_Skeleton_torso_joint_2_x" type="hinge" pos="0 0 0" axis="1.0000002 -0.0000000 0.0000002" range="-25 25" damping="0.39246142"/>
        <joint name="b9_Skeleton_torso_joint_2_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000002 0.0000000" range="-25 25" damping="0.39246142"/>
        <joint name="b9_Skeleton_torso_joint_2_z" type="hinge" pos="0 0 0" axis="-0.0000002 -0.0000000 1.0000002" range="-25 25" damping="0.39246142"/>
        <inertial pos="-0.1252584 0.0000003 -0.0000365" quat="-0.7071076 0.0001030 0.0001028 -0.7071059" mass="6.7789855" diaginertia="0.039246142 0.03446361 0.039246142"/>
        <geom type="capsule" size="0.110449344 0.014809102" pos="-0.1252584 0.0000003 -0.0000365" quat="-0.4999278 0.5000734 0.5000721 -0.4999267" mass="0" friction="0.9 0.005 0.0001"/>
        <body name="b10_Skeleton_arm_joint_R" pos="-0.2504651 -0.0909872 -0.0001242" quat="-0.5119213 0.0000000 -0.8590324 0.0000001">
          <joint name="b10_Skeleton_arm_joint_R_x" type="hinge" pos="0 0 0" axis="1.0000002 0.0000001 -0.0000001" range="-80 80" damping="0.11050731"/>
          <joint name="b10_Skeleton_arm_joint_R_y" type="hinge" pos="0 0 0" axis="-0.0000001 1.0000002 -0.0000001" range="-60 60" damping="0.11050731"/>
          <joint name="b10_Skeleton_arm_joint_R_z" type="hinge" pos="0 0 0" axis="0.0000001 0.0000001 1.0000002" range="-80 80" damping="0.11050731"/>
          <inertial pos="-0.0177732 -0.1077495 0.0521165" quat="-0.1522312 -0.8369170 0.1777482 0.4947739" mass="2.4807136" diaginertia="0.011050731 0.0044843126 0.011050731"/>
          <geom type="capsule" size="0.06281378 0.058190227" pos="-0.0177732 -0.1077495 0.0521165" quat="-0.6994334 -0.4841459 -0.2241711 0.4755450" mass="0" friction="0.9 0.005 0.0001"/>
          <body name="b11_Skeleton_arm_joint_R__2_" pos="-0.0355463 -0.2154990 0.1042329" quat="0.4437554 0.0000000 0.8961480 0.0000000">
            <joint name="b11_Skeleton_arm_joint_R__2__x" type="hinge" pos="0 0 0" axis="1.0000002 0.0000000 0.0000001" range="-80 80" damping="0.023579173"/>
            <joint name="b11_Skeleton_arm_joint_R__2__y" type="hinge" pos="0 0 0" axis="-0.0000000 1.0000002 0.0000001" range="-60 60" damping="0.023579173"/>
            <joint name="b11_Skeleton_arm_joint_R__2__z" type="hinge" pos="0 0 0" axis="-0.0000001 -0.0000001 1.0000002" range="-80 80" damping="0.023579173"/>
            <inertial pos="0.0156851 -0.0715005 -0.0588059" quat="0.3449591 -0.9170887 -0.0161367 -0.1992268" mass="0.8948726" diaginertia="0.0023579174 0.0007420694 0.0023579174"/>
            <geom type="capsule" size="0.0422423 0.051653776" pos="0.0156851 -0.0715005 -0.0588059" quat="-0.4045567 -0.8924025 0.1294642 -0.1522850" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b12_Skeleton_arm_joint_R__3_" pos="0.0313702 -0.1430010 -0.1176117" quat="0.9253077 -0.0000001 -0.3792171 0.0000000">
              <joint name="b12_Skeleton_arm_joint_R__3__x" type="hinge" pos="0 0 0" axis="1.0000002 -0.0000001 -0.0000000" range="-80 80" damping="0.023579173"/>
              <joint name="b12_Skeleton_arm_joint_R__3__y" type="hinge" pos="0 0 0" axis="0.0000001 1.0000002 0.0000002" range="-60 60" damping="0.023579173"/>
              <joint name="b12_Skeleton_arm_joint_R__3__z" type="hinge" pos="0 0 0" axis="-0.0000000 -0.0000002 1.0000002" range="-80 80" damping="0.023579173"/>
              <inertial pos="-0.0301238 -0.0715685 -0.0529506" quat="0.3253126 -0.9241394 0.1158830 0.1634296" mass="1.0034052" diaginertia="0.0026657882 0.0009372394 0.0026657882"/>
              <geom type="capsule" size="0.04496134 0.049024113" pos="-0.0301238 -0.0715685 -0.0529506" quat="-0.4234345 -0.8834960 -0.0336205 0.1975039" mass="0" friction="0.9 0.005 0.0001"/>
            </body>
          </body>
        </body>
        <body name="b13_Skeleton_arm_joint_L__4_" pos="-0.2504657 0.0910142 -0.0001241" quat="-0.6903145 0.0000000 -0.7235096 0.0000000">
          <joint name="b13_Skeleton_arm_joint_L__4__x" type="hinge" pos="0 0 0" axis="1.0000002 0.0000001 -0.0000000" range="-80 80" damping="0.13726279"/>
          <joint name="b13_Skeleton_arm_joint_L__4__y" type="hinge" pos="0 0 0" axis="-0.0000001 1.0000002 -0.0000000" range="-60 60" damping="0.13726279"/>
          <joint name="b13_Skeleton_arm_joint_L__4__z" type="hinge" pos="0 0 0" axis="-0.0000000 0.0000000 1.0000002" range="-80 80" damping="0.13726279"/>
          <inertial pos="0.0066108 0.1077498 0.0546660" quat="0.6686738 0.1393988 -0.7057660 -0.1879831" mass="3.0148141" diaginertia="0.013726279 0.006698748 0.013726279"/>
          <geom type="capsule" size="0.070102416 0.050902106" pos="0.0066108 0.1077498 0.0546660" quat="0.5713936 -0.3742539 -0.3661278 -0.6319760" mass="0" friction="0.9 0.005 0.0001"/>
          <body name="b14_Skeleton_arm_joint_L__3_" pos="0.0132216 0.2154996 0.1093321" quat="0.9974642 0.0000000 0.0711694 0.0000001">
            <joint name="b14_Skeleton_arm_joint_L__3__x" type="hinge" pos="0 0 0" axis="1.0000002 -0.0000001 -0.0000000" range="-80 80" damping="0.021781646"/>
            <joint name="b14_Skeleton_arm_joint_L__3__y" type="hinge" pos="0 0 0" axis="0.0000001 1.0000002 0.0000000" range="-60 60" damping="0.021781646"/>
            <joint name="b14_Skeleton_arm_joint_L__3__z" type="hinge" pos="0 0 0" axis="0.0000000 -0.0000000 1.0000002" range="-80 80" damping="0.021781646"/>
            <inertial pos="-0.0466623 0.0715000 0.0390740" quat="0.8142317 0.3240140 -0.4666570 0.1194698" mass="0.829399" diaginertia="0.0021781647 0.00063519634 0.0021781647"/>
            <geom type="capsule" size="0.04052244 0.053373262" pos="-0.0466623 0.0715000 0.0390740" quat="0.8048612 -0.3466362 -0.4144542 -0.2454984" mass="0" friction="0.9 0.005 0.0001"/>
            <body name="b15_Skeleton_arm_joint_L__2_" pos="-0.0933246 0.1430001 0.0781479" quat="0.9997460 0.0000000 0.0225422 -0.0000000">
              <joint name="b15_Skeleton_arm_joint_L__2__x" type="hinge" pos="0 0 0" axis="1.0000002 0.0000001 0.0000001" range="-80 80" damping="0.021781646"/>
              <joint name="b15_Skeleton_arm_joint_L__2__y" type="hinge" pos="0 0 0" axis="-0.0000001 1.0000002 0.0000000" range="-60 60" damping="0.021781646"/>
              <joint name="b15_Skeleton_arm_joint_L__2__z" type="hinge" pos="0 0 0" axis="-0.0000001 -0.0000000 1.0000002" range="-80 80" damping="0.021781646"/>
              <inertial pos="-0.0464607 0.0686691 0.0354688" quat="0.8035053 0.3212386 -0.4848929 0.1267434" mass="1.0752752" diaginertia="0.0026721477 0.0011334458 0.0026721477"/>
              <geom type="capsule" size="0.04803607 0.042141944" pos="-0.0464607 0.0686691 0.0354688" quat="0.7953141 -0.3410141 -0.4324922 -0.2532500" mass="0" friction="0.9 0.005 0.0001"/>
            </body>
          </body>
        </body>
        <body name="b16_Skeleton_neck_joint_2" pos="-0.3654848 0.0000030 0.0196172" quat="0.0245869 0.0000000 -0.9996977 0.0000000">
          <joint name="b16_Skeleton_neck_joint_2_x" type="hinge" pos="0 0 0" axis="1.0000005 -0.0000000 -0.0000000" range="-40 40" damping="0.39246142"/>
          <joint name="b16_Skeleton_neck_joint_2_y" type="hinge" pos="0 0 0" axis="0.0000000 1.0000005 -0.0000000" range="-45 45" damping="0.39246142"/>
          <joint name="b16_Skeleton_neck_joint_2_z" type="hinge" pos="0 0 0" axis="0.0000000 0.0000000 1.0000005" range="-40 40" damping="0.39246142"/>
          <inertial pos="0.1601512 -0.0000001 -0.0079681" quat="0.0175742 -0.7068886 -0.7068881 0.0175742" mass="18.55624" diaginertia="0.20020929 0.20020929 0.20020929"/>
          <geom type="capsule" size="0.16423553 0.000001" pos="0.1601512 -0.0000001 -0.0079681" quat="-0.4874188 -0.5122726 -0.5122722 -0.4874186" mass="0" friction="0.9 0.005 0.0001"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b1_leg_joint_R_1"/>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b2_leg_joint_R_2"/>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b5_leg_joint_L_1"/>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b6_leg_joint_L_2"/>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b9_Skeleton_torso_joint_2"/>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b10_Skeleton_arm_joint_R"/>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b13_Skeleton_arm_joint_L__4_"/>
    <exclude body1="b0_Skeleton_torso_joint_1" body2="b16_Skeleton_neck_joint_2"/>
    <exclude body1="b1_leg_joint_R_1" body2="b2_leg_joint_R_2"/>
    <exclude body1="b1_leg_joint_R_1" body2="b3_leg_joint_R_3"/>
    <exclude body1="b1_leg_joint_R_1" body2="b5_leg_joint_L_1"/>
    <exclude body1="b1_leg_joint_R_1" body2="b9_Skeleton_torso_joint_2"/>
    <exclude body1="b2_leg_joint_R_2" body2="b3_leg_joint_R_3"/>
    <exclude body1="b2_leg_joint_R_2" body2="b4_leg_joint_R_5"/>
    <exclude body1="b3_leg_joint_R_3" body2="b4_leg_joint_R_5"/>
    <exclude body1="b3_leg_joint_R_3" body2="b7_leg_joint_L_3"/>
    <exclude body1="b3_leg_joint_R_3" body2="b8_leg_joint_L_5"/>
    <exclude body1="b4_leg_joint_R_5" body2="b7_leg_joint_L_3"/>
    <exclude body1="b4_leg_joint_R_5" body2="b8_leg_joint_L_5"/>
    <exclude body1="b5_leg_joint_L_1" body2="b6_leg_joint_L_2"/>
    <exclude body1="b5_leg_joint_L_1" body2="b7_leg_joint_L_3"/>
    <exclude body1="b5_leg_joint_L_1" body2="b9_Skeleton_torso_joint_2"/>
    <exclude body1="b6_leg_joint_L_2" body2="b7_leg_joint_L_3"/>
    <exclude body1="b6_leg_joint_L_2" body2="b8_leg_joint_L_5"/>
    <exclude body1="b7_leg_joint_L_3" body2="b8_leg_joint_L_5"/>
    <exclude body1="b9_Skeleton_torso_joint_2" body2="b10_Skeleton_arm_joint_R"/>
    <exclude body1="b9_Skeleton_torso_joint_2" body2="b11_Skeleton_arm_joint_R__2_"/>
    <exclude body1="b9_Skeleton_torso_joint_2" body2="b13_Skeleton_arm_joint_L__4_"/>
    <exclude body1="b9_Skeleton_torso_joint_2" body2="b14_Skeleton_arm_joint_L__3_"/>
    <exclude body1="b9_Skeleton_torso_joint_2" body2="b16_Skeleton_neck_joint_2"/>
    <exclude body1="b10_Skeleton_arm_joint_R" body2="b11_Skeleton_arm_joint_R__2_"/>
    <exclude body1="b10_Skeleton_arm_joint_R" body2="b12_Skeleton_arm_joint_R__3_"/>
    <exclude body1="b10_Skeleton_arm_joint_R" body2="b13_Skeleton_arm_joint_L__4_"/>
    <exclude body1="b10_Skeleton_arm_joint_R" body2="b16_Skeleton_neck_joint_2"/>
    <exclude body1="b11_Skeleton_arm_joint_R__2_" body2="b12_Skeleton_arm_joint_R__3_"/>
    <exclude body1="b13_Skeleton_arm_joint_L__4_" body2="b14_Skeleton_arm_joint_L__3_"/>
    <exclude body1="b13_Skeleton_arm_joint_L__4_" body2="b15_Skeleton_arm_joint_L__2_"/>
    <exclude body1="b13_Skeleton_arm_joint_L__4_" body2="b16_Skeleton_neck_joint_2"/>
    <exclude body1="b14_Skeleton_arm_joint_L__3_" body2="b15_Skeleton_arm_joint_L__2_"/>
  </contact>
</mujoco>
