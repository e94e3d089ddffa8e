<?xml version="1.0"?>
<!--
  strabo model: normal human RIGHT eye with idealized (prismatic) rectus pulleys,
  after Wei 2011 (dissertation) §5.3-5.4 — the variant with serial strand segments for the LR
  and MR (three thirds, posterior to anterior, following the muscle's cross-section profile),
  used for the pursuit stretch ratios (Wei Fig 5.9). Everything else equals
  normal_idealized.urdf; the muscle-law calibration was made on that model and is kept here (static
  tensions differ slightly: the thin anterior LR third stretches more); the tonic set was
  recomputed for this model with `strabo tonic` at the same level 0.08. The left eye is this model's mirror image
  (select it with the eye option set to left).

  Frames and units. The head frame has its origin at the globe centre (centre of rotation),
  x = subject's right (temporal for this eye), y = anterior (primary line of sight), z = up.
  The URDF part is in SI (metres, kg) so standard URDF tools read it; attributes of the
  <strabo> extension carry their unit in their name (_mm, _gf, _s).

  Sources (see README "Citations"; flags as in docs/reference/anatomy.md):
  [Orbit]  Orbit 1.8 default normal eye "Orbit_Norm" (Miller et al. 1995), as carried in the
           SEE++ "Orbit-Data" scenario (SEE-KID example .eye files) [D], docs/reference/anatomy.md §1.3.
  [Wei]    Wei 2011 §5.3.1: globe radius 12.43 mm (= Volkmann/Robinson), passive elasticity
           0.5 g/deg after Robinson 1981.
  [UPAT]   Filip, Stanev & Moustakas 2018 (UPAT OpenSim eye model) [R/D], docs/reference/anatomy.md §4.2, §5.
  [MRI]    3 T MRI of 80 normal adults, PubMed 19643971 [R], docs/reference/anatomy.md §3.2.
  CHOSEN   a value chosen by the strabo developers where no published number exists; the reason
           is given beside it.
-->
<robot name="normal_idealized_segmented">
  <link name="head"/>

  <!-- A Fick gimbal (horizontal about -z = abduction for the right eye, then vertical about x,
       then torsion about y = extorsion) so URDF viewers can pose the globe. strabo itself
       mobilizes the globe with one ball joint (see <globe mobilizer="ball">). -->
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
    <!-- mass 7.5 g [UPAT ms.tex]; inertia of a uniform sphere, 2/5 m r^2 with r = 12.43 mm
         (4.635e-7 kg m^2; data sheet gives 4.64e-7 [X]) -->
    <inertial>
      <mass value="0.0075"/>
      <inertia ixx="4.635e-07" ixy="0" ixz="0" iyy="4.635e-07" iyz="0" izz="4.635e-07"/>
    </inertial>
    <!-- radius 12.43 mm [Wei §5.3.1; Volkmann 1869 via SEE++ manual] -->
    <visual><geometry><sphere radius="0.01243"/></geometry></visual>
  </link>

  <!-- Rectus pulleys: prismatic joints at the Orbit_Norm pulley positions [Orbit] (all 6 mm
       behind the globe centre, 13 mm off the antero-posterior axis). The axis of each is the
       muscle's tangent at the pulley in primary position, d ∝ û(next) - û(origin)
       (docs/reference/modeling.md; checked by tests/test_model_files.cpp to 0.5°).
       Pulley mass 1 mg and damping 0.03 N·s/m: CHOSEN. The idealized pulley is massless in
       Wei's model; a Simbody Slider needs a mass. Each ring is held along its rod by its
       suspension (stiffness_gf_per_mm below, 10-20 gf/mm): the damping makes that 1 mg
       mass-spring critically damped (MR/IR, 2 sqrt(k m) = 0.028 N·s/m) or over-damped
       (LR/SR), so the ring follows its balance within ~0.3 ms instead of ringing at 2 kHz
       (the earlier 0.0005 N·s/m, chosen for a free ring, left it 2 % damped and made the
       integrators crawl); tests/test_mechanics.cpp checks that 10x lighter, 10x less damped
       pulleys change a movement by < 0.02°.
       The limits are required by URDF for prismatic joints; strabo does not use them. -->
  <joint name="pulley_LR" type="prismatic">
    <parent link="head"/><child link="pulley_LR"/>
    <origin xyz="0.013 -0.006 0.0003" rpy="0 0 0"/>
    <axis xyz="0.32460 0.94583 0.00659"/>
    <limit lower="-0.01" upper="0.01" effort="1" velocity="1"/>
    <dynamics damping="0.03"/>
  </joint>
  <link name="pulley_LR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>

  <joint name="pulley_MR" type="prismatic">
    <parent link="head"/><child link="pulley_MR"/>
    <origin xyz="-0.013 -0.006 0.0001" rpy="0 0 0"/>
    <axis xyz="0.12567 0.99184 -0.02150"/>
    <limit lower="-0.01" upper="0.01" effort="1" velocity="1"/>
    <dynamics damping="0.03"/>
  </joint>
  <link name="pulley_MR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>

  <joint name="pulley_SR" type="prismatic">
    <parent link="head"/><child link="pulley_SR"/>
    <origin xyz="-0.0045 -0.006 0.013" rpy="0 0 0"/>
    <axis xyz="0.40058 0.90829 0.12062"/>
    <limit lower="-0.01" upper="0.01" effort="1" velocity="1"/>
    <dynamics damping="0.03"/>
  </joint>
  <link name="pulley_SR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>

  <joint name="pulley_IR" type="prismatic">
    <parent link="head"/><child link="pulley_IR"/>
    <origin xyz="-0.0045 -0.006 -0.013" rpy="0 0 0"/>
    <axis xyz="0.41623 0.89946 -0.13315"/>
    <limit lower="-0.01" upper="0.01" effort="1" velocity="1"/>
    <dynamics damping="0.03"/>
  </joint>
  <link name="pulley_IR"><inertial><mass value="1e-06"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>

  <strabo format_version="1" eye="right">
    <globe link="globe" mobilizer="ball">
      <!-- Passive orbital restraint, linear Voigt element on the rotation vector.
           Stiffness 0.5 g/deg at the globe surface [Wei §5.3.1 after Robinson 1981]
           (compare 0.45 gf/deg orbital tissue, Sklavos et al. 2005; 1.05/0.94 g/deg total
           horizontal restraint incl. muscles, Collins et al. 1981).
           Time constant 0.013 s, i.e. damping = stiffness x 0.013 s: CHOSEN as the short time
           constant of the classic two-time-constant plant (13 ms, Harris & Wolpert 1998
           parameters; Robinson's T2 ~ 0.01 s; docs/reference/anatomy.md §5). The long time constant
           (~0.2 s) emerges from the muscles' force-velocity relation (step response:
           examples/step_response.cpp); a 0.224 s orbital element would need ~45 gf of extra
           agonist force at 400°/s and caps saccades near 280°/s. -->
      <restraint stiffness_gf_per_deg="0.5" time_constant_s="0.013"/>
    </globe>

    <!-- One Hill-type law for all muscles, scaled by each muscle's strength (the Orbit/SEE++
         practice of scaling every EOM from the LR curves, docs/reference/anatomy.md §3.1, §4.1).
         Strain e = l/L0 - 1, L0 = relaxed (denervated) length [Orbit].
         passive_slack_strain 0.17: Orbit/SEE++ elastic force is ~0 below 17 % stretch of L0
           [R, SEE++ manual kraeftemodell.htm]; primary-position strains of the Orbit_Norm recti
           are 0.15-0.18, so recti start slightly taut in primary position, as observed.
         active_peak_strain 0.45, active_width 0.6: CHOSEN so a fully innervated LR at its
           length in 50° abduction gives ~60 gf (Collins et al. 1981: 59.1 gf, range 48-103).
         passive_slope 0.42 Fmax per unit strain, toe 0.01: CHOSEN so the static antagonist
           tension follows Collins et al. 1975's parabolic locus: ~10-12 gf from primary to 30°
           into the off direction (their minimum 8-12 gf ~15° off), rising beyond (the leash).
         leash_strain 0.20 above slack (strain 0.37), leash_exponent 15: Orbit/SEE++ steepen
           the elastic curve beyond ~40 % stretch of L0 (the "leash") [R, SEE++ manual]; the
           exponent is CHOSEN so the LR reaches ~38 gf at 45° abduction (Collins 1975: ~40 g).
           The Orbit 1.8 closed-form curves Wei used were not obtainable (docs/reference/anatomy.md §8);
           tests/test_physiology.cpp checks both Collins data sets.
         hill_a 0.25: Hill's a/F0 (Hill 1938), the classic value; CHOSEN for the shortening branch.
         eccentric_max 1.5: lengthening force plateau (Katz 1939 ~1.5-1.8 F0); CHOSEN. -->
    <muscle_law active_peak_strain="0.45" active_width="0.6" passive_slack_strain="0.17"
                passive_slope="0.42" passive_toe_strain="0.01"
                leash_strain="0.2" leash_exponent="15" hill_a="0.25" eccentric_max="1.5"/>

    <!-- Ring suspension: each ring is held along its rod by a linear spring about its
         primary-position equilibrium (so primary position is unchanged), stiffness_gf_per_mm
         = Orbit_Norm's pulley stiffness MR 20, LR 10, SR 10, IR 20 gf/mm [Orbit,
         docs/reference/anatomy.md §1.3]. Orbit applies it to the pulley's displacement; strabo
         applies it along the rod, the ring's one freedom (CHOSEN). Without it (the attribute
         absent, its default 0) the ring is Wei's frictionless ring on a rod, with no axial
         equilibrium but the shortest path: the MR ring then slid 16.5 mm back along its rod at
         (10, 20) deg, where MRI shows rectus pulleys moving a few millimetres at most (Kono,
         Clark & Demer 2002; Clark & Demer 2006: < 2 mm). -->
    <pulley name="pulley_LR" joint="pulley_LR" kind="idealized" stiffness_gf_per_mm="10"/>
    <pulley name="pulley_MR" joint="pulley_MR" kind="idealized" stiffness_gf_per_mm="20"/>
    <pulley name="pulley_SR" joint="pulley_SR" kind="idealized" stiffness_gf_per_mm="10"/>
    <pulley name="pulley_IR" joint="pulley_IR" kind="idealized" stiffness_gf_per_mm="20"/>

    <!-- Muscles. origin_mm, pulley and L0/tendon: [Orbit]. insertion_mm: the Orbit_Norm
         insertion direction projected radially onto the 12.43 mm globe [X] (Orbit_Norm stores
         insertions at 12.0-13.0 mm from the centre; the shift is 0.01-0.6 mm).
         max_force_gf: LR 150 gf = the UPAT LR maximal isometric force 1.471 N [UPAT]; the
         others are the LR value times the Orbit/SEE++ relative contractile strengths (the
         cross-section scaling of Orbit) MR 1.04, SR 0.80, IR 0.94, SO 0.41, IO 0.38
         [Orbit, docs/reference/anatomy.md §3.1] (UPAT's own values agree within 4 %).
         cross_section_mm2: maximal cross-section [MRI] (larger of the two planes measured);
         SR: the study gives only the SR+levator complex, so SR = 0.80 x LR (CHOSEN, from the
         relative strength); IO: not measured, 0.38 x LR (CHOSEN likewise).
         max_velocity_per_s: unloaded shortening velocity, the same 188 mm/s for every muscle
         [UPAT: v_max in optimal fibre lengths/s chosen so that v_max·l_opt = 15.7 rad/s x 12 mm,
         a 900°/s peak; e.g. LR 3.8483 x 48.98 mm], expressed here per relaxed length L0 [X].
         Strands: each rectus has a global (GL) and an orbital (OL) layer strand of equal
         cross-section (radius 1/sqrt 2 of the muscle's), innervated equally in the idealized
         model [Wei §5.4]. tonic_innervation: the primary-position set computed by
         `strabo tonic` with level 0.08: the set closest to a uniform
         level 0.08 (CHOSEN: it puts the horizontal recti at ~9-11 gf in primary position,
         Collins et al. 1975) that balances the globe in primary position. -->
    <muscle name="LR" origin_mm="-13 -34 -1" insertion_mm="10.4525 6.7268 0"
            relaxed_length_mm="36.2" tendon_length_mm="8.7" cross_section_mm2="32.3"
            max_force_gf="150" max_velocity_per_s="5.207"
            segment_area="1 1 0.536">
      <!-- segment_area: relative cross-sections of the posterior, middle and anterior thirds.
           [MRI] LR 17.3 mm2 at the posterior globe (anterior third) and 32.3 mm2 7 mm behind it
           (middle third): 17.3/32.3 = 0.536; posterior third CHOSEN equal to the middle (not
           measured). -->
      <via pulley="pulley_LR"/>
      <strand name="GL" area_fraction="0.5" tonic_innervation="0.083199"/>
      <strand name="OL" area_fraction="0.5" tonic_innervation="0.083199"/>
    </muscle>
    <muscle name="MR" origin_mm="-17 -30 1" insertion_mm="-9.1628 8.3993 0"
            relaxed_length_mm="31.0" tendon_length_mm="4.0" cross_section_mm2="25.5"
            max_force_gf="156" max_velocity_per_s="6.081"
            segment_area="0.749 0.749 1">
      <!-- segment_area: [MRI] MR 25.5 mm2 at the posterior globe (anterior third), 19.1 mm2
           7 mm behind (middle): 19.1/25.5 = 0.749; posterior third CHOSEN equal to the middle. -->
      <via pulley="pulley_MR"/>
      <strand name="GL" area_fraction="0.5" tonic_innervation="0.07685"/>
      <strand name="OL" area_fraction="0.5" tonic_innervation="0.07685"/>
    </muscle>
    <muscle name="SR" origin_mm="-15 -31.8 3.6" insertion_mm="1.501 6.3042 10.607"
            relaxed_length_mm="32.4" tendon_length_mm="5.7" cross_section_mm2="25.84"
            max_force_gf="120" max_velocity_per_s="5.818">
      <via pulley="pulley_SR"/>
      <strand name="GL" area_fraction="0.5" tonic_innervation="0.0828"/>
      <strand name="OL" area_fraction="0.5" tonic_innervation="0.0828"/>
    </muscle>
    <muscle name="IR" origin_mm="-17 -31.8 -2.4" insertion_mm="1.5061 7.0284 -10.1409"
            relaxed_length_mm="34.4" tendon_length_mm="5.4" cross_section_mm2="29.5"
            max_force_gf="141" max_velocity_per_s="5.48">
      <via pulley="pulley_IR"/>
      <strand name="GL" area_fraction="0.5" tonic_innervation="0.074844"/>
      <strand name="OL" area_fraction="0.5" tonic_innervation="0.074844"/>
    </muscle>
    <!-- SO: annulus origin, then through the trochlea (a fixed ring, [Orbit]) and its long
         tendon over the globe. -->
    <muscle name="SO" origin_mm="-18 -31.5 5" insertion_mm="2.3285 -3.341 11.744"
            relaxed_length_mm="36.0" tendon_length_mm="20.0" cross_section_mm2="10.5"
            max_force_gf="61.5" max_velocity_per_s="5.236">
      <via name="trochlea" position_mm="-15.3 8 11.8"/>
      <strand area_fraction="1" tonic_innervation="0.066001"/>
    </muscle>
    <!-- IO: one contractile strand from its origin on the anterior orbital floor; its 1 mm
         tendon [Orbit] is part of the path. Its Orbit_Norm primary strain is 0.06 (vs 0.15-0.18
         for the other muscles): taken as published. -->
    <muscle name="IO" origin_mm="-13 8 -15.5" insertion_mm="9.3232 -7.0937 -4.1549"
            relaxed_length_mm="28.0" tendon_length_mm="1.0" cross_section_mm2="12.27"
            max_force_gf="57" max_velocity_per_s="6.732">
      <strand area_fraction="1" tonic_innervation="0.091414"/>
    </muscle>
  </strabo>
</robot>
