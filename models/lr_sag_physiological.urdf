<?xml version="1.0"?>
<!-- strabo model (format 1), written by strabo. SI units in the
     URDF part; the <strabo> extension uses the units in its attribute names. -->
<!--
  Sagging LR (Wei 2011 §5.5.4; Rutar & Demer 2009): band_SR_LR and suspension_LR_sup keep 0.065 of their strength (CHOSEN: the degeneration is not quantified in the sources),
  LR relaxed lengths +10 % (Wei). Tonic innervation kept: the patient's drive is the normal one.
-->
<robot name="lr_sag_physiological">
  <link name="head"/>
  <!-- Fick gimbal for URDF viewers; strabo itself mobilizes the globe with a ball joint. -->
  <joint name="globe_horizontal" type="continuous">
    <parent link="head"/><child link="globe_fick_h"/><axis xyz="0 0 -1"/>
  </joint>
  <link name="globe_fick_h"/>
  <joint name="globe_vertical" type="continuous">
    <parent link="globe_fick_h"/><child link="globe_fick_v"/><axis xyz="1 0 0"/>
  </joint>
  <link name="globe_fick_v"/>
  <joint name="globe_torsion" type="continuous">
    <parent link="globe_fick_v"/><child link="globe"/><axis xyz="0 1 0"/>
  </joint>
  <link name="globe">
    <inertial><mass value="0.0075"/><inertia ixx="4.635e-07" ixy="0" ixz="0" iyy="4.635e-07" iyz="0" izz="4.635e-07"/></inertial>
    <visual><geometry><sphere radius="0.01243"/></geometry></visual>
  </link>
  <joint name="pulley_LR" type="floating">
    <parent link="head"/><child link="pulley_LR"/>
    <origin xyz="0.013 -0.006 0.0003" rpy="0 0 0"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="pulley_LR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>
  <joint name="pulley_MR" type="floating">
    <parent link="head"/><child link="pulley_MR"/>
    <origin xyz="-0.013 -0.006 0.0001" rpy="0 0 0"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="pulley_MR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>
  <joint name="pulley_SR" type="floating">
    <parent link="head"/><child link="pulley_SR"/>
    <origin xyz="-0.0045 -0.006 0.013" rpy="0 0 0"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="pulley_SR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>
  <joint name="pulley_IR" type="floating">
    <parent link="head"/><child link="pulley_IR"/>
    <origin xyz="-0.0045 -0.006 -0.013" rpy="0 0 0"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="pulley_IR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>
  <joint name="pulley_IO" type="floating">
    <parent link="head"/><child link="pulley_IO"/>
    <origin xyz="-0.001724495193 7.220045227e-05 -0.01274621802" rpy="0 0 0"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="pulley_IO"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>
  <strabo format_version="1" eye="right">
    <derivation pathology="LR sag=0.065"/>
    <globe link="globe" mobilizer="ball">
      <restraint stiffness_gf_per_deg="0.5" time_constant_s="0.013"/>
    </globe>
    <muscle_law active_peak_strain="0.45" active_width="0.6" passive_slack_strain="0.17" passive_slope="0.42" passive_toe_strain="0.01" leash_strain="0.2" leash_exponent="15" hill_a="0.25" eccentric_max="1.5"/>
    <pulley name="pulley_LR" joint="pulley_LR" kind="physiological" axis="0.3245995168 0.9458285921 0.006589990191"/>
    <pulley name="pulley_MR" joint="pulley_MR" kind="physiological" axis="0.1256698879 0.991839115 -0.02149998082"/>
    <pulley name="pulley_SR" joint="pulley_SR" kind="physiological" axis="0.4005791498 0.9082880722 0.120619744"/>
    <pulley name="pulley_IR" joint="pulley_IR" kind="physiological" axis="0.4162290371 0.8994579191 -0.133149692"/>
    <pulley name="pulley_IO" joint="pulley_IO" kind="physiological" axis="0.8046597755 -0.5638739981 0.1859267598"/>
    <muscle name="LR" origin_mm="-13 -34 -1" insertion_mm="10.4525 6.7268 0" relaxed_length_mm="39.82" tendon_length_mm="8.7" cross_section_mm2="32.3" max_force_gf="250" max_velocity_per_s="5.207">
      <via pulley="pulley_LR"/>
      <strand name="GL" area_fraction="0.6" tonic_innervation="0.08467854292"/>
      <strand name="OL" area_fraction="0.4" tonic_innervation="0.08467854292" relaxed_length_mm="35.67954558" inserts_on="pulley"/>
    </muscle>
    <muscle name="MR" origin_mm="-17 -30 1" insertion_mm="-9.1628 8.3993 0" relaxed_length_mm="31" tendon_length_mm="4" cross_section_mm2="25.5" max_force_gf="260" max_velocity_per_s="6.081">
      <via pulley="pulley_MR"/>
      <strand name="GL" area_fraction="0.6" tonic_innervation="0.07521645976"/>
      <strand name="OL" area_fraction="0.4" tonic_innervation="0.07521645976" relaxed_length_mm="21.20407321" inserts_on="pulley"/>
    </muscle>
    <muscle name="SR" origin_mm="-15 -31.8 3.6" insertion_mm="1.501 6.3042 10.607" relaxed_length_mm="32.4" tendon_length_mm="5.7" cross_section_mm2="25.84" max_force_gf="200" max_velocity_per_s="5.818">
      <via pulley="pulley_SR"/>
      <strand name="GL" area_fraction="0.6" tonic_innervation="0.0824944539"/>
      <strand name="OL" area_fraction="0.4" tonic_innervation="0.0824944539" relaxed_length_mm="25.2460985" inserts_on="pulley"/>
    </muscle>
    <muscle name="IR" origin_mm="-17 -31.8 -2.4" insertion_mm="1.5061 7.0284 -10.1409" relaxed_length_mm="34.4" tendon_length_mm="5.4" cross_section_mm2="29.5" max_force_gf="235" max_velocity_per_s="5.48">
      <via pulley="pulley_IR"/>
      <strand name="GL" area_fraction="0.6" tonic_innervation="0.07490856051"/>
      <strand name="OL" area_fraction="0.4" tonic_innervation="0.07490856051" relaxed_length_mm="26.2965849" inserts_on="pulley"/>
    </muscle>
    <muscle name="SO" origin_mm="-18 -31.5 5" insertion_mm="2.3285 -3.341 11.744" relaxed_length_mm="36" tendon_length_mm="20" cross_section_mm2="10.5" max_force_gf="61.5" max_velocity_per_s="5.236">
      <via name="trochlea" position_mm="-15.3 8 11.8"/>
      <strand area_fraction="1" tonic_innervation="0.06526868319"/>
    </muscle>
    <muscle name="IO" origin_mm="-13 8 -15.5" insertion_mm="9.3232 -7.0937 -4.1549" relaxed_length_mm="28" tendon_length_mm="1" cross_section_mm2="12.27" max_force_gf="57" max_velocity_per_s="6.732">
      <via pulley="pulley_IO"/>
      <strand area_fraction="1" tonic_innervation="0.09205951937"/>
    </muscle>
    <elastic name="coupling_LR" kind="coupling" muscle="LR" attach_mm="3" a="pulley_LR" rest_length_mm="3" scale_gf="6.118297278" exponent="0"/>
    <elastic name="coupling_MR" kind="coupling" muscle="MR" attach_mm="3" a="pulley_MR" rest_length_mm="3" scale_gf="6.118297278" exponent="0"/>
    <elastic name="coupling_SR" kind="coupling" muscle="SR" attach_mm="3" a="pulley_SR" rest_length_mm="3" scale_gf="6.118297278" exponent="0"/>
    <elastic name="coupling_IR" kind="coupling" muscle="IR" attach_mm="3" a="pulley_IR" rest_length_mm="3" scale_gf="6.118297278" exponent="0"/>
    <elastic name="band_LR_IO" kind="band" a="pulley_LR" b="globe" b_position_mm="9.323171882 -7.093678606 -4.154887469" rest_length_mm="5.878879167" scale_gf="18.35489183" exponent="0"/>
    <elastic name="band_SR_LR" kind="band" a="pulley_SR" b="pulley_LR" rest_length_mm="21.62267329" scale_gf="1.193067969" exponent="0"/>
    <elastic name="band_IR_IO" kind="band" a="pulley_IO" b="globe" b_position_mm="-1.771245527 0.1063461882 -12.41353886" rest_length_mm="0.2324697839" scale_gf="0.3823935799" exponent="0"/>
    <elastic name="suspension_LR_sup" kind="suspension" a="orbit" a_position_mm="17.45376505 -5.280331478 15.65076721" b="pulley_LR" rest_length_mm="5.333333333" scale_gf="0.5513299131" exponent="0.5904871715"/>
    <elastic name="suspension_LR_inf" kind="suspension" a="orbit" a_position_mm="19.28847769 -4.742220949 -14.35854836" b="pulley_LR" rest_length_mm="5.333333333" scale_gf="8.481998663" exponent="0.5904871715"/>
    <elastic name="suspension_MR_inf" kind="suspension" a="orbit" a_position_mm="-11.60903256 -2.013289288 -15.33280102" b="pulley_MR" rest_length_mm="5.333333333" scale_gf="0.2746040536" exponent="1.759697964"/>
    <elastic name="suspension_MR_sup" kind="suspension" a="orbit" a_position_mm="-11.36128516 0.4915772614 14.63182846" b="pulley_MR" rest_length_mm="5.333333333" scale_gf="0.2746040536" exponent="1.759697964"/>
    <elastic name="suspension_SR_nasal" kind="suspension" a="orbit" a_position_mm="-17.00672307 3.762901982 15.06582256" b="pulley_SR" rest_length_mm="5.333333333" scale_gf="0.4242045969" exponent="1.592251666"/>
    <elastic name="suspension_SR_temp" kind="suspension" a="orbit" a_position_mm="10.17062248 -8.533495154 18.86124886" b="pulley_SR" rest_length_mm="5.333333333" scale_gf="0.4242045969" exponent="1.592251666"/>
    <elastic name="suspension_IR_temp" kind="suspension" a="orbit" a_position_mm="10.1588662 -10.58536828 -17.48241447" b="pulley_IR" rest_length_mm="5.333333333" scale_gf="0.6476741329" exponent="1.433263376"/>
    <elastic name="suspension_IR_nasal" kind="suspension" a="orbit" a_position_mm="-15.67646671 4.787722692 -16.83557439" b="pulley_IR" rest_length_mm="5.333333333" scale_gf="0.6476741329" exponent="1.433263376"/>
  </strabo>
</robot>
