"""Models without ground contacts fly bit-identically to the same models with them (in the air a contact adds
exactly zero force), and the project's c172p is the installed package's file less its contacts."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.aircraft_registry import PROJECT_AIRCRAFT_DIR, model_xml
from study.world.flight.model_copies import bundled_xml, derived_xml, main
from study.world.flight.vehicle import AircraftInit

# one skid below the CG and one wingtip (metres, structural frame of host_uav.xml: CG at x = 0.60)
_CONTACTS = """<ground_reactions>
    <contact type="BOGEY" name="SKID">
      <location unit="M"> <x> 0.70 </x> <y> 0.0 </y> <z> -0.20 </z> </location>
      <static_friction> 0.5 </static_friction> <dynamic_friction> 0.4 </dynamic_friction>
      <rolling_friction> 0.1 </rolling_friction> <spring_coeff unit="N/M"> 2000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 200 </damping_coeff> <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group> <retractable> 0 </retractable>
    </contact>
    <contact type="STRUCTURE" name="TIP">
      <location unit="M"> <x> 0.62 </x> <y> 1.4478 </y> <z> 0.0 </z> </location>
      <static_friction> 1 </static_friction> <dynamic_friction> 1 </dynamic_friction>
      <spring_coeff unit="N/M"> 2000 </spring_coeff> <damping_coeff unit="N/M/SEC"> 200 </damping_coeff>
    </contact>
  </ground_reactions>"""


def _flight(model: str, aircraft_dir: Path, init: AircraftInit, manoeuvre: bool, contacts: int) -> np.ndarray:
    a = JSBSimAircraft(model, aircraft_dir=aircraft_dir)
    assert a.fdm.get_ground_reactions().get_num_gear_units() == contacts
    a.reset(init)
    a.hold_line(init.heading_rad + 0.2, -init.position_ned_m[2] + 10.0, init.airspeed_m_s + 2.0)
    rows = []
    for k in range(150):  # 15 s
        s = a.advance(0.1)
        if manoeuvre and k == 50:
            a.command_rates(0.05, 0.1)
        rows.append(np.r_[s.position_ned_m, s.velocity_ned_m_s, s.roll_rad, s.pitch_rad, s.yaw_rad, s.airspeed_m_s])
    return np.array(rows)


def test_the_c172p_copy_is_the_package_file_without_contacts_and_flies_identically():
    assert main([]) == 0  # the committed copy is what the installed jsbsim derives
    text = model_xml("c172p").read_text()
    assert model_xml("c172p") == PROJECT_AIRCRAFT_DIR / "c172p" / "c172p.xml"
    assert "<contact" not in text and "<contact" in bundled_xml("c172p").read_text()
    assert text == derived_xml("c172p")
    init = AircraftInit("c172p", (0.0, 0.0, -300.0), 0.3, 0.0, 50.0)
    copy = _flight("c172p", PROJECT_AIRCRAFT_DIR, init, manoeuvre=False, contacts=0)
    bundled = _flight("c172p", bundled_xml("c172p").parents[1], init, manoeuvre=False, contacts=7)
    assert np.array_equal(copy, bundled)
    assert np.ptp(copy[:, 1]) > 20.0  # it flew: turned onto the new line


def test_host_uav_flies_identically_with_ground_contacts(tmp_path):
    folder = tmp_path / "host_contacts"
    shutil.copytree(PROJECT_AIRCRAFT_DIR / "host_uav", folder)
    xml = (folder / "host_uav.xml").read_text()
    assert xml.count("<ground_reactions/>") == 1
    (folder / "host_contacts.xml").write_text(xml.replace("<ground_reactions/>", _CONTACTS))
    init = AircraftInit("host_uav", (0.0, 0.0, -200.0), 0.0, 0.0, 20.0)
    without = _flight("host_uav", PROJECT_AIRCRAFT_DIR, init, manoeuvre=True, contacts=0)
    with_contacts = _flight("host_contacts", tmp_path, init, manoeuvre=True, contacts=2)
    assert np.array_equal(without, with_contacts)
    assert abs(without[-1, 8] - without[0, 8]) > 0.3  # the manoeuvre turned it
