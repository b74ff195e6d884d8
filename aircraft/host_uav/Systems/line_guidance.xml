<?xml version="1.0"?>
<!--
  Straight-line guidance of host_uav inside JSBSim: the carrot-chasing law of study/world/flight/guidance.py
  (PathFollower.command on a StraightPath), writing the rate autopilot's commands. It flies the host's planned
  path while the SAA is inactive and holds an intruder's line; Python only switches it on and off and writes the
  line once (study/world/flight/line_guidance.py), instead of computing the law at 10 Hz. The law, as in guidance.py:

    carrot     c = p0 + (s + L) d,  s = (p - p0) . d,  L = max(L_min, |v| lookahead_s)
    course     chi_d = atan2(c_e - p_e, c_n - p_n),   chi = atan2(v_e, v_n)
    flight path gamma_d = atan2(-(c_d - p_d), hypot(c_n - p_n, c_e - p_e)),   gamma = atan2(-v_d, hypot(v_n, v_e))
    yaw rate   r = k_chi wrap(chi_d - chi) cos(theta),  pitch rate q = k_gamma (gamma_d - gamma), each clipped

  with p the position in the local NED plane of the encounter (from ECEF: p = R_ne (x_ecef - x0), both written
  by Python), v the NED velocity, both relative to the air mass when a steady wind is set (p - w t, v - w, t the
  encounter time from guide/t0-sec): the planned path drifts with the air, as in study/encounter/engine.py.

  Rate: execrate="12", once per 0.1 s at JSBSim's 120 Hz step, the rate the Python law ran at; the commands are
  held in between. The channel runs on the steps 12, 24, ... after a reset (JSBSim counts frames from the reset),
  i.e. on the state at each 0.1 s frame of an encounter, the state the Python law was given; loaded after the
  rate autopilot (host_uav.xml), its command takes effect from the next step, as Python's did. Units: SI
  inside; JSBSim's feet converted here.
  guide/enabled 0: the autopilot's command properties keep what Python wrote (the SAA's rates).
-->
<system name="line_guidance">

  <property value="0"> guide/enabled </property>
  <property value="0"> guide/t0-sec </property>
  <!-- R_ne rows and the ECEF origin (m) of the encounter's local tangent plane -->
  <property value="1"> guide/rne-00 </property> <property value="0"> guide/rne-01 </property>
  <property value="0"> guide/rne-02 </property> <property value="0"> guide/rne-10 </property>
  <property value="1"> guide/rne-11 </property> <property value="0"> guide/rne-12 </property>
  <property value="0"> guide/rne-20 </property> <property value="0"> guide/rne-21 </property>
  <property value="1"> guide/rne-22 </property>
  <property value="0"> guide/ecef0-x-m </property> <property value="0"> guide/ecef0-y-m </property>
  <property value="0"> guide/ecef0-z-m </property>
  <!-- the line: a point (NED, m) and its unit direction; the air-mass velocity (NED, m/s) -->
  <property value="0"> guide/point-n-m </property> <property value="0"> guide/point-e-m </property>
  <property value="0"> guide/point-d-m </property>
  <property value="1"> guide/dir-n </property> <property value="0"> guide/dir-e </property>
  <property value="0"> guide/dir-d </property>
  <property value="0"> guide/wind-n-m_sec </property> <property value="0"> guide/wind-e-m_sec </property>
  <property value="0"> guide/wind-d-m_sec </property>
  <!-- PathFollower's parameters (its defaults; Python writes the ones it flies) -->
  <property value="8"> guide/lookahead-sec </property>
  <property value="50"> guide/min-lookahead-m </property>
  <property value="0.5"> guide/course-gain-1_sec </property>
  <property value="0.5"> guide/flight-path-gain-1_sec </property>
  <property value="0.35"> guide/pitch-rate-limit-rad_sec </property>
  <property value="0.35"> guide/yaw-rate-limit-rad_sec </property>

  <channel name="line-guidance" execrate="12">
    <fcs_function name="guide/t-sec">
      <function><difference><p> simulation/sim-time-sec </p><p> guide/t0-sec </p></difference></function>
    </fcs_function>
    <!-- ECEF offset from the origin, m -->
    <fcs_function name="guide/dx-m">
      <function><difference><product><p> position/ecef-x-ft </p><v> 0.3048 </v></product>
        <p> guide/ecef0-x-m </p></difference></function>
    </fcs_function>
    <fcs_function name="guide/dy-m">
      <function><difference><product><p> position/ecef-y-ft </p><v> 0.3048 </v></product>
        <p> guide/ecef0-y-m </p></difference></function>
    </fcs_function>
    <fcs_function name="guide/dz-m">
      <function><difference><product><p> position/ecef-z-ft </p><v> 0.3048 </v></product>
        <p> guide/ecef0-z-m </p></difference></function>
    </fcs_function>
    <!-- air-mass position relative to the line's point: R_ne (x - x0) - w t - p0 -->
    <fcs_function name="guide/rel-n-m">
      <function><difference>
        <sum><product><p> guide/rne-00 </p><p> guide/dx-m </p></product>
          <product><p> guide/rne-01 </p><p> guide/dy-m </p></product>
          <product><p> guide/rne-02 </p><p> guide/dz-m </p></product></sum>
        <sum><product><p> guide/wind-n-m_sec </p><p> guide/t-sec </p></product><p> guide/point-n-m </p></sum>
      </difference></function>
    </fcs_function>
    <fcs_function name="guide/rel-e-m">
      <function><difference>
        <sum><product><p> guide/rne-10 </p><p> guide/dx-m </p></product>
          <product><p> guide/rne-11 </p><p> guide/dy-m </p></product>
          <product><p> guide/rne-12 </p><p> guide/dz-m </p></product></sum>
        <sum><product><p> guide/wind-e-m_sec </p><p> guide/t-sec </p></product><p> guide/point-e-m </p></sum>
      </difference></function>
    </fcs_function>
    <fcs_function name="guide/rel-d-m">
      <function><difference>
        <sum><product><p> guide/rne-20 </p><p> guide/dx-m </p></product>
          <product><p> guide/rne-21 </p><p> guide/dy-m </p></product>
          <product><p> guide/rne-22 </p><p> guide/dz-m </p></product></sum>
        <sum><product><p> guide/wind-d-m_sec </p><p> guide/t-sec </p></product><p> guide/point-d-m </p></sum>
      </difference></function>
    </fcs_function>
    <!-- air-relative NED velocity, m/s -->
    <fcs_function name="guide/vn-m_sec">
      <function><difference><product><p> velocities/v-north-fps </p><v> 0.3048 </v></product>
        <p> guide/wind-n-m_sec </p></difference></function>
    </fcs_function>
    <fcs_function name="guide/ve-m_sec">
      <function><difference><product><p> velocities/v-east-fps </p><v> 0.3048 </v></product>
        <p> guide/wind-e-m_sec </p></difference></function>
    </fcs_function>
    <fcs_function name="guide/vd-m_sec">
      <function><difference><product><p> velocities/v-down-fps </p><v> 0.3048 </v></product>
        <p> guide/wind-d-m_sec </p></difference></function>
    </fcs_function>
    <!-- s + L: along-track distance of the carrot from the line's point -->
    <fcs_function name="guide/carrot-s-m">
      <function><sum>
        <product><p> guide/rel-n-m </p><p> guide/dir-n </p></product>
        <product><p> guide/rel-e-m </p><p> guide/dir-e </p></product>
        <product><p> guide/rel-d-m </p><p> guide/dir-d </p></product>
        <max><p> guide/min-lookahead-m </p><product><p> guide/lookahead-sec </p><sqrt><sum>
          <pow><p> guide/vn-m_sec </p><v> 2 </v></pow><pow><p> guide/ve-m_sec </p><v> 2 </v></pow>
          <pow><p> guide/vd-m_sec </p><v> 2 </v></pow></sum></sqrt></product></max>
      </sum></function>
    </fcs_function>
    <!-- vector to the carrot, NED -->
    <fcs_function name="guide/tc-n-m">
      <function><difference><product><p> guide/carrot-s-m </p><p> guide/dir-n </p></product>
        <p> guide/rel-n-m </p></difference></function>
    </fcs_function>
    <fcs_function name="guide/tc-e-m">
      <function><difference><product><p> guide/carrot-s-m </p><p> guide/dir-e </p></product>
        <p> guide/rel-e-m </p></difference></function>
    </fcs_function>
    <fcs_function name="guide/tc-d-m">
      <function><difference><product><p> guide/carrot-s-m </p><p> guide/dir-d </p></product>
        <p> guide/rel-d-m </p></difference></function>
    </fcs_function>
    <!-- course error, wrapped to (-pi, pi] by atan2(sin, cos) -->
    <fcs_function name="guide/course-error-rad">
      <function><atan2>
        <sin><difference><atan2><p> guide/tc-e-m </p><p> guide/tc-n-m </p></atan2>
          <atan2><p> guide/ve-m_sec </p><p> guide/vn-m_sec </p></atan2></difference></sin>
        <cos><difference><atan2><p> guide/tc-e-m </p><p> guide/tc-n-m </p></atan2>
          <atan2><p> guide/ve-m_sec </p><p> guide/vn-m_sec </p></atan2></difference></cos>
      </atan2></function>
    </fcs_function>
    <fcs_function name="guide/flight-path-error-rad">
      <function><difference>
        <atan2><product><v> -1 </v><p> guide/tc-d-m </p></product>
          <sqrt><sum><pow><p> guide/tc-n-m </p><v> 2 </v></pow><pow><p> guide/tc-e-m </p><v> 2 </v></pow></sum></sqrt>
        </atan2>
        <atan2><product><v> -1 </v><p> guide/vd-m_sec </p></product>
          <sqrt><sum><pow><p> guide/vn-m_sec </p><v> 2 </v></pow><pow><p> guide/ve-m_sec </p><v> 2 </v></pow></sum></sqrt>
        </atan2>
      </difference></function>
    </fcs_function>
    <fcs_function name="guide/yaw-rate-cmd-rad_sec">
      <function><max><product><v> -1 </v><p> guide/yaw-rate-limit-rad_sec </p></product><min>
        <p> guide/yaw-rate-limit-rad_sec </p>
        <product><p> guide/course-gain-1_sec </p><p> guide/course-error-rad </p>
          <cos><p> attitude/theta-rad </p></cos></product>
      </min></max></function>
    </fcs_function>
    <fcs_function name="guide/pitch-rate-cmd-rad_sec">
      <function><max><product><v> -1 </v><p> guide/pitch-rate-limit-rad_sec </p></product><min>
        <p> guide/pitch-rate-limit-rad_sec </p>
        <product><p> guide/flight-path-gain-1_sec </p><p> guide/flight-path-error-rad </p></product>
      </min></max></function>
    </fcs_function>
    <!-- enabled: the law's rates become the autopilot's commands; disabled: they keep what Python wrote -->
    <fcs_function name="guide/ap-yaw-rate-out">
      <function><ifthen><ge><p> guide/enabled </p><v> 0.5 </v></ge>
        <p> guide/yaw-rate-cmd-rad_sec </p><p> ap/yaw-rate-cmd-rad_sec </p></ifthen></function>
      <output> ap/yaw-rate-cmd-rad_sec </output>
    </fcs_function>
    <fcs_function name="guide/ap-pitch-rate-out">
      <function><ifthen><ge><p> guide/enabled </p><v> 0.5 </v></ge>
        <p> guide/pitch-rate-cmd-rad_sec </p><p> ap/pitch-rate-cmd-rad_sec </p></ifthen></function>
      <output> ap/pitch-rate-cmd-rad_sec </output>
    </fcs_function>
  </channel>

</system>
