name: kesla25rh_like
description: >
  Reference single-grip head resembling the Kesla 25RH: one-piece frame, two 350 mm
  spiked feed rollers on hinged arms, two upper and two lower mobile delimbing knives,
  a fixed knife on the frame and a saw at the butt end. Geometry is given in the
  clamping plane (x along the feed, y clamping, origin on the trunk axis at the roller
  station), on the left (+y) side; "mirrored" arms get the right side by reflection.
  Linkage dimensions, masses, inertias and pressures are engineering assumptions
  (no drawing of the 25RH is published); the roller size, motor limit and power are the
  manufacturer's and the paper's figures.
architecture: one_piece
citations:
  kesla: >
    Kesla Oyj (2013). Kesla 25RH harvester head, product data: feed roller diameter
    350 mm, required hydraulic power 75-100 kW.
  paper: >
    Modelling and simulation of an harvester head mechanism (ECOMEF), §4.2: roller motor
    limit 2500 N*m per roller given by the manufacturer, speed-controlled roller drives.
  assumption: >
    headopt engineering assumption for a head of this class (no published value);
    chosen so that the static clamp is about 19 kN per roller and 4 kN per knife at a
    300 mm trunk. Replace with drawing data when available.
reference_trunk_diameter: {value: 300 mm, unit: m, citation: assumption}
knife_friction:
  value: 0.3
  unit: "1"
  citation: assumption
drive:
  max_torque_per_roller: {value: 2500 N*m, unit: N*m, citation: paper}
  power_available: {value: 100 kW, unit: W, citation: kesla}
  roller_inertia: {value: 1.2 kg*m^2, unit: kg*m^2, citation: assumption}
frame:
  tilt_support: {value: [0 mm, 650 mm], unit: m, citation: assumption}
  fixed_knife: {value: [-450 mm, 0 mm], unit: m, citation: assumption}
  saw: {value: [700 mm, 0 mm], unit: m, citation: assumption}
arms:
  upper_knife:
    kind: knife
    station: upper_knives
    component: plain_knife
    pivot: {value: [-800 mm, 180 mm], unit: m, citation: assumption}
    tip: {value: [-450 mm, 150 mm], unit: m, citation: assumption}
    mass: {value: 40 kg, unit: kg, citation: assumption}
    inertia: {value: 0.6 kg*m^2, unit: kg*m^2, citation: assumption}
    open_limit: {value: 25 deg, unit: rad, citation: assumption}
    close_limit: {value: 20 deg, unit: rad, citation: assumption}
    cylinder:
      frame_anchor: {value: [-500 mm, 550 mm], unit: m, citation: assumption}
      arm_anchor: {value: [-650 mm, 180 mm], unit: m, citation: assumption}
      piston_area: {value: 6.4 cm^2, unit: m^2, citation: assumption}
      pressure: {value: 16 MPa, unit: Pa, citation: assumption}
  roller:
    kind: roller
    station: rollers
    component: kesla_350
    pivot: {value: [-400 mm, 420 mm], unit: m, citation: assumption}
    tip: {value: [0 mm, 335 mm], unit: m, citation: assumption}
    mass: {value: 120 kg, unit: kg, citation: assumption}
    inertia: {value: 2.0 kg*m^2, unit: kg*m^2, citation: assumption}
    open_limit: {value: 25 deg, unit: rad, citation: assumption}
    close_limit: {value: 20 deg, unit: rad, citation: assumption}
    cylinder:
      frame_anchor: {value: [-50 mm, 800 mm], unit: m, citation: assumption}
      arm_anchor: {value: [-150 mm, 420 mm], unit: m, citation: assumption}
      piston_area: {value: 20 cm^2, unit: m^2, citation: assumption}
      pressure: {value: 16 MPa, unit: Pa, citation: assumption}
  lower_knife:
    kind: knife
    station: lower_knives
    component: plain_knife
    pivot: {value: [100 mm, 180 mm], unit: m, citation: assumption}
    tip: {value: [450 mm, 150 mm], unit: m, citation: assumption}
    mass: {value: 40 kg, unit: kg, citation: assumption}
    inertia: {value: 0.6 kg*m^2, unit: kg*m^2, citation: assumption}
    open_limit: {value: 25 deg, unit: rad, citation: assumption}
    close_limit: {value: 20 deg, unit: rad, citation: assumption}
    cylinder:
      frame_anchor: {value: [400 mm, 550 mm], unit: m, citation: assumption}
      arm_anchor: {value: [250 mm, 180 mm], unit: m, citation: assumption}
      piston_area: {value: 6.4 cm^2, unit: m^2, citation: assumption}
      pressure: {value: 16 MPa, unit: Pa, citation: assumption}
