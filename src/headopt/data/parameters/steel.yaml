name: steel
description: >
  Allowable bending stresses of the knife and spike steel for the strength constraints
  (headopt.laws.strength). Steel: quenched and tempered 42CrMo4 (1.7225); minimum yield
  strengths from EN 10083-3 by ruling section. The allowable stress is the yield
  strength divided by a safety factor of 1.5, which is a headopt ASSUMPTION (static
  check; no fatigue or impact factor), not a standard's requirement.
citations:
  en10083_3: >
    EN 10083-3:2006, Steels for quenching and tempering, Part 3: technical delivery
    conditions for alloy steels. 42CrMo4 +QT minimum yield strength Re: 900 MPa
    (d <= 16 mm), 750 MPa (16 < d <= 40 mm), 650 MPa (40 < d <= 100 mm).
  assumption: >
    headopt modelling assumption: static safety factor 1.5 on yield; knives
    (plate <= 16 mm thick) and spikes (rods <= 40 mm) of 42CrMo4 +QT.
parameters:
  safety_factor: {value: 1.5, unit: '1', citation: assumption}
  knife:
    yield_strength: {value: 900 MPa, unit: Pa, citation: en10083_3, description: "42CrMo4 +QT, ruling section <= 16 mm"}
    allowable_stress: {value: 600 MPa, unit: Pa, citation: assumption, description: yield_strength / safety_factor}
  spike:
    yield_strength: {value: 750 MPa, unit: Pa, citation: en10083_3, description: "42CrMo4 +QT, ruling section 16-40 mm"}
    allowable_stress: {value: 500 MPa, unit: Pa, citation: assumption, description: yield_strength / safety_factor}
