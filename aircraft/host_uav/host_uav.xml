<?xml version="1.0"?>
<!--
  host_uav: an Aerosonde-class small fixed-wing UAV (11 kg, 2.9 m span, 1.5 kW electric pusher),
  written for this project from the published Aerosonde parameters of Beard & McLain.

  SOURCES
    [BM]   R. W. Beard and T. W. McLain, "Small Unmanned Aircraft: Theory and Practice",
           Princeton University Press, 2012, Appendix E ("Airframe parameters"), Aerosonde UAV;
           numbers as revised by the authors in the book's companion code, randybeard/mavsim_public,
           file mavsim_python/parameters/aerosonde_parameters.py (sections "Physical Parameters",
           "Longitudinal Coefficients", "Lateral Coefficients", "Propeller thrust / torque
           parameters (see addendum by McLain)"). The revised set replaces the printed 2012 Table E.2
           (13.5 kg, CL_alpha = 3.45, Cm_alpha = -0.38, Cm_q = -3.6, ...) and is the one the authors
           use for trim at 25 m/s.
    [BMeq] same book, Ch. 4 (eqs. 4.9-4.19): force/moment model; nondimensional rates
           q c / (2 Va), p b / (2 Va), r b / (2 Va); moments about the centre of mass.
    [OURS] our modelling choice, stated where made.

  quantity                    value       unit     source
  mass                        11.0        kg       [BM] mass
  Jx (ixx)                    0.8244      kg m^2   [BM] Jx
  Jy (iyy)                    1.135       kg m^2   [BM] Jy
  Jz (izz)                    1.759       kg m^2   [BM] Jz
  Jxz (ixz)                   0.1204      kg m^2   [BM] Jxz (Jxz = integral of x z dm, body FRD;
                                                   JSBSim 1.3 takes ixz with that sign, see
                                                   JSBSim issue #125)
  wing area S                 0.55        m^2      [BM] S_wing
  span b                      2.8956      m        [BM] b
  mean chord c                0.18994     m        [BM] c
  aspect ratio AR             15.24       -        b^2 / S
  Oswald factor e             0.9         -        [BM] e
  CL0                         0.23        -        [BM] C_L_0
  CL_alpha                    5.61        1/rad    [BM] C_L_alpha
  CL_q                        7.95        1/rad    [BM] C_L_q
  CL_delta_e                  0.13        1/rad    [BM] C_L_delta_e
  CD0                         0.043       -        [BM] C_D_0 (parasite drag at zero alpha)
  induced drag                CL^2/(pi e AR)  -    [BMeq] eq. 4.11 form (replaces [BM]'s linear
                                                   C_D_alpha = 0.03, which has no induced drag)
  CD_delta_e                  0.0135      1/rad    [BM] C_D_delta_e, applied to |delta_e|
  Cm0                         0.0135      -        [BM] C_m_0
  Cm_alpha                    -2.74       1/rad    [BM] C_m_alpha
  Cm_q                        -38.21      1/rad    [BM] C_m_q
  Cm_delta_e                  -0.99       1/rad    [BM] C_m_delta_e
  CY_beta                     -0.98       1/rad    [BM] C_Y_beta
  CY_p, CY_r                  0, 0        1/rad    [BM]
  CY_delta_a                  0.075       1/rad    [BM] C_Y_delta_a
  CY_delta_r                  0.19        1/rad    [BM] C_Y_delta_r
  Cl_beta                     -0.13       1/rad    [BM] C_ell_beta
  Cl_p                        -0.51       1/rad    [BM] C_ell_p
  Cl_r                        0.25        1/rad    [BM] C_ell_r
  Cl_delta_a                  0.17        1/rad    [BM] C_ell_delta_a
  Cl_delta_r                  0.0024      1/rad    [BM] C_ell_delta_r
  Cn_beta                     0.073       1/rad    [BM] C_n_beta
  Cn_p                        0.069       1/rad    [BM] C_n_p
  Cn_r                        -0.095      1/rad    [BM] C_n_r
  Cn_delta_a                  -0.011      1/rad    [BM] C_n_delta_a
  Cn_delta_r                  -0.069      1/rad    [BM] C_n_delta_r
  CL_max                      1.30        -        [OURS] typical of a small-UAV wing at
                                                   Re ~ 2.5e5 ([BM]'s blended model with
                                                   alpha0 = 0.47 rad would give an unphysical 2.9)
  stall alpha                 13.9        deg      [OURS] from the lift table (linear to 8 deg, then a
                                                   parabolic fillet with zero slope at CL_max)
  CL_min / negative stall     -0.90 / -13.1  - / deg  [OURS], same construction from -10 deg
  post-stall lift             0.8 sin(2 alpha)  -  [OURS] flat-plate-like, blended in over 10 deg
                                                   past the stall with a cosine ramp w(alpha)
  post-stall drag             + 1.2 w(alpha) sin^2(alpha)  -  [OURS] separated-flow drag
  elevator max deflection     +-30        deg      [OURS] (not given in [BM])
  aileron max deflection      +-25        deg      [OURS]
  rudder max deflection       +-25        deg      [OURS]
  propulsion                  see Engines/host_uav_motor.xml, Engines/host_uav_prop.xml

  Lift/drag tables, generated from the formulas above (alpha in rad):
    attached:  CL = 0.23 + 5.61 alpha  for -10 deg <= alpha <= 8 deg; parabolic fillets to CL_max
               1.30 at 13.86 deg and CL_min -0.90 at -13.08 deg;
    stalled:   CL = (1 - w) CL_max + w 0.8 sin(2 alpha), w = (1 - cos(pi x)) / 2,
               x = clip((|alpha| - |alpha_stall|) / 10 deg, 0, 1); mirrored for negative alpha;
    drag:      CD = 0.043 + CL^2 / (pi 0.9 15.24) + 1.2 w sin^2(alpha).

  DERIVED NUMBERS (sea-level ISA, rho = 1.225 kg/m^3, at 11 kg)
    stall speed  V_s = sqrt(2 m g / (rho S CL_max)) = 15.7 m/s (clean, 1 g, CL_max = 1.30)
    static margin -Cm_alpha / CL_alpha = 0.49 of the mean chord (neutral point aft of the CG)
    minimum trim speed 16.5 m/s: elevator-limited (-30 deg holds alpha 11.1 deg at most, below the
        13.9 deg stall), so a 1 g stall is not reachable with the elevator alone.
    JSBSim trim at 100 m ISA (alpha, elevator, throttle):
        16.5 m/s  11.09 deg  -29.9 deg  0.103
        20 m/s     6.19 deg  -16.4 deg  0.139   (propeller 4080 rpm, thrust 8.6 N)
        25 m/s     3.07 deg   -7.7 deg  0.225
        30 m/s     1.37 deg   -3.0 deg  0.361   (propeller 5896 rpm, thrust 14.3 N)
    15 m/s is below the stall speed and does not trim. See aircraft/README.md.

  SIGN CONVENTIONS (same as JSBSim's c172p and [BM])
    fcs/elevator-pos-rad > 0: trailing edge down, nose-down moment (Cm_delta_e < 0).
    fcs/left-aileron-pos-rad > 0 (= delta_a): right-wing-down roll moment (Cl_delta_a > 0);
        fcs/right-aileron-pos-rad = -delta_a (reported only).
    fcs/rudder-pos-rad > 0: trailing edge left, nose-LEFT yaw moment (Cn_delta_r < 0).
    Surfaces = clip(fcs/<axis>-cmd-norm + fcs/<pitch|roll|yaw>-trim-cmd-norm, -1, 1) times the
    maximum deflection (linear); throttle-pos = clip(throttle-cmd-norm, 0, 1), torque-limited.

  STRUCTURAL FRAME (JSBSim: x aft, y right, z up; origin at the nose, metres)
    CG = aerodynamic reference point = eyepoint = visual reference point at x = 0.60 m, z = 0,
    so [BM]'s moments about the centre of mass apply unchanged. The pusher propeller is on the
    x axis behind the CG (thrust line through the CG, as [BM] assume).
-->
<fdm_config name="host_uav" version="2.0" release="ALPHA"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">

  <fileheader>
    <author> saa-envelope project </author>
    <filecreationdate> 2024-12-13 </filecreationdate>
    <version> 1.0 </version>
    <description> Aerosonde-class small fixed-wing UAV from Beard and McLain's published parameters </description>
    <reference refID="BM" author="R. W. Beard, T. W. McLain"
               title="Small Unmanned Aircraft: Theory and Practice, Appendix E (Aerosonde), revised values in mavsim_public aerosonde_parameters.py"
               date="2012"/>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.55 </wingarea>
    <wingspan unit="M"> 2.8956 </wingspan>
    <chord unit="M"> 0.18994 </chord>
    <location name="AERORP" unit="M">
      <x> 0.60 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
    <location name="EYEPOINT" unit="M">
      <x> 0.60 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
    <location name="VRP" unit="M">
      <x> 0.60 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2"> 0.8244 </ixx>
    <iyy unit="KG*M2"> 1.135 </iyy>
    <izz unit="KG*M2"> 1.759 </izz>
    <ixz unit="KG*M2"> 0.1204 </ixz>
    <emptywt unit="KG"> 11.0 </emptywt>
    <location name="CG" unit="M">
      <x> 0.60 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
  </mass_balance>

  <!-- No ground contacts. The study ends every flight at 20 m above ground (study.world.flight.aircraft.DivergenceLimits
       .min_agl_m), where no contact point (all within 1.5 m of the CG) can touch, so contacts would add exactly
       zero force; JSBSim still locates each of them against the terrain every step, ~15 % of a step with the six
       skids and wingtips this model had (flights bit-identical without them; aircraft/README.md). [OURS] -->
  <ground_reactions/>

  <propulsion>
    <engine file="host_uav_motor">
      <thruster file="host_uav_prop">
        <location unit="M"> <x> 1.05 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orient unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orient>
      </thruster>
    </engine>
  </propulsion>

  <!-- The inner-loop rate autopilot writes fcs/{elevator,aileron,rudder,throttle}-cmd-norm.
       JSBSim loads every <system> before <flight_control> and runs the channels in load order,
       so its outputs reach the surface mapping below in the same frame. File resolved from
       this aircraft's Systems/ folder. -->
  <system file="rate_autopilot"/>
  <!-- Straight-line guidance (the planned path, an intruder's line) writes the autopilot's rate commands. Loaded
       after the autopilot: a command it computes from the state after step n reaches the autopilot in step n + 1,
       as a command Python writes between two steps does. -->
  <system file="line_guidance"/>

  <flight_control name="host_uav_fcs">
    <!-- As in JSBSim's c172p: surface = command + trim command. JSBSim's trimmer (do_simple_trim)
         moves fcs/pitch-trim-cmd-norm for the pitch axis and fcs/aileron-cmd-norm,
         fcs/rudder-cmd-norm, fcs/throttle-cmd-norm for the others. -->
    <channel name="Pitch">
      <summer name="fcs/pitch-trim-sum">
        <input> fcs/elevator-cmd-norm </input>
        <input> fcs/pitch-trim-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/elevator-control">
        <input> fcs/pitch-trim-sum </input>
        <domain> <min> -1.0 </min> <max> 1.0 </max> </domain>
        <range> <min> -0.5236 </min> <max> 0.5236 </max> </range>
        <clipto> <min> -0.5236 </min> <max> 0.5236 </max> </clipto>
        <output> fcs/elevator-pos-rad </output>
      </aerosurface_scale>
    </channel>
    <channel name="Roll">
      <summer name="fcs/roll-trim-sum">
        <input> fcs/aileron-cmd-norm </input>
        <input> fcs/roll-trim-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/aileron-control">
        <input> fcs/roll-trim-sum </input>
        <domain> <min> -1.0 </min> <max> 1.0 </max> </domain>
        <range> <min> -0.4363 </min> <max> 0.4363 </max> </range>
        <clipto> <min> -0.4363 </min> <max> 0.4363 </max> </clipto>
        <output> fcs/left-aileron-pos-rad </output>
      </aerosurface_scale>
      <pure_gain name="fcs/right-aileron-control">
        <input> fcs/left-aileron-pos-rad </input>
        <gain> -1.0 </gain>
        <output> fcs/right-aileron-pos-rad </output>
      </pure_gain>
    </channel>
    <channel name="Yaw">
      <summer name="fcs/yaw-trim-sum">
        <input> fcs/rudder-cmd-norm </input>
        <input> fcs/yaw-trim-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/rudder-control">
        <input> fcs/yaw-trim-sum </input>
        <domain> <min> -1.0 </min> <max> 1.0 </max> </domain>
        <range> <min> -0.4363 </min> <max> 0.4363 </max> </range>
        <clipto> <min> -0.4363 </min> <max> 0.4363 </max> </clipto>
        <output> fcs/rudder-pos-rad </output>
      </aerosurface_scale>
    </channel>
    <!-- Throttle: the command, limited by a motor torque (current) limit. JSBSim's electric
         engine gives constant power P = throttle * 1500 W, i.e. unbounded torque P / omega at
         low propeller speed; with the propeller at rest this spins it to absurd RPM in one
         step (and makes JSBSim's trim steady-state solver diverge). Real ESCs limit current:
         torque <= KQ * I_lim = 0.0659 N m/A * 45 A = 2.97 N m (I_lim = 45 A is [OURS]), i.e.
         power <= 2.97 N m * omega + 0.3 W (the 0.3 W floor lets the motor start from rest).
         As a throttle fraction: limit = 2.073e-4 * rpm + 2.0e-4. Inactive in flight
         (limit > 1 above 4830 rpm; at 20 m/s trim the propeller turns 4080 rpm with
         throttle 0.14 against a limit of 0.85). -->
    <channel name="Throttle">
      <fcs_function name="fcs/throttle-torque-limit-norm">
        <function>
          <sum>
            <product>
              <property> propulsion/engine/propeller-rpm </property>
              <value> 2.073e-4 </value>
            </product>
            <value> 2.0e-4 </value>
          </sum>
        </function>
      </fcs_function>
      <fcs_function name="fcs/throttle-control">
        <function>
          <min>
            <property> fcs/throttle-cmd-norm </property>
            <property> fcs/throttle-torque-limit-norm </property>
          </min>
        </function>
        <clipto> <min> 0.0 </min> <max> 1.0 </max> </clipto>
        <output> fcs/throttle-pos-norm </output>
      </fcs_function>
    </channel>
  </flight_control>

  <aerodynamics>
    <!-- Range JSBSim's trim searches for alpha: below the stall (13.9 deg). -->
    <alphalimits unit="DEG">
      <min> -5.0 </min>
      <max> 13.5 </max>
    </alphalimits>
    <!-- Forces: wind axes (LIFT, DRAG, SIDE); moments: body axes about AERORP = CG. -->
    <axis name="LIFT">
      <function name="aero/force/lift_alpha">
        <description> Lift from alpha with stall: table CL(alpha), includes CL0 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <table>
            <independentVar lookup="row"> aero/alpha-rad </independentVar>
            <tableData>
           -1.57080   -0.0000
           -1.04720   -0.6928
           -0.78540   -0.8000
           -0.61087   -0.7518
           -0.52360   -0.6928
           -0.45379   -0.6304
           -0.40143   -0.5755
           -0.34907   -0.5978
           -0.29671   -0.7491
           -0.26180   -0.8560
           -0.24435   -0.8892
           -0.22689   -0.8999
           -0.20944   -0.8814
           -0.19199   -0.8312
           -0.17453   -0.7491
           -0.13963   -0.5533
           -0.06981   -0.1617
            0.00000    0.2300
            0.06981    0.6217
            0.13963    1.0133
            0.15708    1.1029
            0.17453    1.1757
            0.19199    1.2318
            0.20944    1.2712
            0.22689    1.2939
            0.24190    1.3000
            0.26180    1.2713
            0.27925    1.2043
            0.31416    0.9954
            0.34907    0.7689
            0.38397    0.6172
            0.41888    0.5945
            0.47124    0.6472
            0.52360    0.6928
            0.61087    0.7518
            0.78540    0.8000
            1.04720    0.6928
            1.57080    0.0000
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/force/lift_q">
        <description> Lift from pitch rate, CL_q = 7.95 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/ci2vel </property>
          <property> velocities/q-aero-rad_sec </property>
          <value> 7.95 </value>
        </product>
      </function>
      <function name="aero/force/lift_elevator">
        <description> Lift from elevator, CL_delta_e = 0.13 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/elevator-pos-rad </property>
          <value> 0.13 </value>
        </product>
      </function>
    </axis>

    <axis name="DRAG">
      <function name="aero/force/drag_alpha">
        <description> Parasite + induced + separated drag: table CD(alpha) </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <table>
            <independentVar lookup="row"> aero/alpha-rad </independentVar>
            <tableData>
           -1.57080    1.2430
           -1.04720    0.9541
           -0.78540    0.6578
           -0.61087    0.4509
           -0.52360    0.3541
           -0.45379    0.2828
           -0.40143    0.2339
           -0.34907    0.1613
           -0.29671    0.0902
           -0.26180    0.0671
           -0.24435    0.0628
           -0.22689    0.0618
           -0.20944    0.0610
           -0.19199    0.0590
           -0.17453    0.0560
           -0.13963    0.0501
           -0.06981    0.0436
            0.00000    0.0442
            0.06981    0.0520
            0.13963    0.0668
            0.15708    0.0712
            0.17453    0.0751
            0.19199    0.0782
            0.20944    0.0805
            0.22689    0.0818
            0.24190    0.0822
            0.26180    0.0831
            0.27925    0.0866
            0.31416    0.1081
            0.34907    0.1516
            0.38397    0.2063
            0.41888    0.2497
            0.47124    0.3000
            0.52360    0.3541
            0.61087    0.4509
            0.78540    0.6578
            1.04720    0.9541
            1.57080    1.2430
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/force/drag_elevator">
        <description> Drag from elevator, CD_delta_e = 0.0135 on |delta_e| </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/mag-elevator-pos-rad </property>
          <value> 0.0135 </value>
        </product>
      </function>
    </axis>

    <axis name="SIDE">
      <function name="aero/force/side_beta">
        <description> Side force from sideslip, CY_beta = -0.98 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/beta-rad </property>
          <value> -0.98 </value>
        </product>
      </function>
      <function name="aero/force/side_aileron">
        <description> Side force from aileron, CY_delta_a = 0.075 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/left-aileron-pos-rad </property>
          <value> 0.075 </value>
        </product>
      </function>
      <function name="aero/force/side_rudder">
        <description> Side force from rudder, CY_delta_r = 0.19 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> 0.19 </value>
        </product>
      </function>
    </axis>

    <axis name="ROLL">
      <function name="aero/moment/roll_beta">
        <description> Dihedral effect, Cl_beta = -0.13 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/beta-rad </property>
          <value> -0.13 </value>
        </product>
      </function>
      <function name="aero/moment/roll_p">
        <description> Roll damping, Cl_p = -0.51 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/p-aero-rad_sec </property>
          <value> -0.51 </value>
        </product>
      </function>
      <function name="aero/moment/roll_r">
        <description> Roll from yaw rate, Cl_r = 0.25 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/r-aero-rad_sec </property>
          <value> 0.25 </value>
        </product>
      </function>
      <function name="aero/moment/roll_aileron">
        <description> Roll from aileron, Cl_delta_a = 0.17 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/left-aileron-pos-rad </property>
          <value> 0.17 </value>
        </product>
      </function>
      <function name="aero/moment/roll_rudder">
        <description> Roll from rudder, Cl_delta_r = 0.0024 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> 0.0024 </value>
        </product>
      </function>
    </axis>

    <axis name="PITCH">
      <function name="aero/moment/pitch_0">
        <description> Pitching moment at zero alpha, Cm0 = 0.0135 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <value> 0.0135 </value>
        </product>
      </function>
      <function name="aero/moment/pitch_alpha">
        <description> Static stability, Cm_alpha = -2.74 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> aero/alpha-rad </property>
          <value> -2.74 </value>
        </product>
      </function>
      <function name="aero/moment/pitch_q">
        <description> Pitch damping, Cm_q = -38.21 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> aero/ci2vel </property>
          <property> velocities/q-aero-rad_sec </property>
          <value> -38.21 </value>
        </product>
      </function>
      <function name="aero/moment/pitch_elevator">
        <description> Elevator power, Cm_delta_e = -0.99 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> fcs/elevator-pos-rad </property>
          <value> -0.99 </value>
        </product>
      </function>
    </axis>

    <axis name="YAW">
      <function name="aero/moment/yaw_beta">
        <description> Weathercock stability, Cn_beta = 0.073 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/beta-rad </property>
          <value> 0.073 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_p">
        <description> Yaw from roll rate, Cn_p = 0.069 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/p-aero-rad_sec </property>
          <value> 0.069 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_r">
        <description> Yaw damping, Cn_r = -0.095 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/r-aero-rad_sec </property>
          <value> -0.095 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_aileron">
        <description> Adverse yaw, Cn_delta_a = -0.011 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/left-aileron-pos-rad </property>
          <value> -0.011 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_rudder">
        <description> Rudder power, Cn_delta_r = -0.069 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> -0.069 </value>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
