# Quickstart: the equivalent adhesion coefficient of three spike types on a 350 mm
# roller, over the trunk diameters of a hardwood harvester (runs in seconds).
#   headopt run studies/quickstart.yaml      ->  reports/quickstart/report.html
name: quickstart
description: >
  c_adh of spikes 16x14, 20x14 and 22x14 mm on a 350 mm roller (24 rows, 4/5 spikes)
  against trunk diameter, at an 8 kN clamp force, with the paper's mean admissible
  stresses (22.14 MPa across, 24.14 MPa along the fibres).
kind: cadh_map
seed: 20261213
parameters: {set: paper_reference}
cadh_map:
  roller:
    width: 200 mm
    rows: 24
    spikes_per_row_odd: 4
    spikes_per_row_even: 5
    phase: 0 deg
    front_cut_angle: 30 deg
    back_cut_angle: 60 deg
  spike_types:
    - {name: 16x14, diameter: 16 mm, height: 14 mm}
    - {name: 20x14, diameter: 20 mm, height: 14 mm}
    - {name: 22x14, diameter: 22 mm, height: 14 mm}
  roller_diameters: [350 mm]
  trunk_diameters: {start: 150 mm, stop: 500 mm, num: 8}
  clamp_force: 8 kN
