# The paper's Fig. 11: c_adh against trunk diameter for spike types and roller diameters.
name: cadh_map
description: >
  Equivalent adhesion coefficient of the spiked feed roller against trunk diameter, for
  the spike types 16x14, 20x14 and 22x14 mm and roller diameters 150, 250 and 350 mm
  (the range of the paper's gripping tests, Table 1), at an 8 kN clamp force.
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
  roller_diameters: [150 mm, 250 mm, 350 mm]
  trunk_diameters: {start: 150 mm, stop: 600 mm, num: 19}
  clamp_force: 8 kN
