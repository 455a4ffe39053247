name: rollers
description: >
  Spiked feed-roller patterns. kesla_350 is a reference resembling the rollers of the
  Kesla 25RH head (350 mm rollers, as the paper states); r250 and r150 are smaller
  variants spanning the roller diameters of the paper's gripping tests (150-350 mm).
  Rows and spikes per row are within the paper's tested levels (24-48 rows, 4/5-5/6
  spikes); the exact counts and the widths are assumptions. Row 0 (at the phase angle
  from the contact normal) is an odd row, with the odd spike count, so its centre spike
  is the paper's reference spike. The spike type is given in extra.default_spike
  (a key of the spikes parameter set).
citations:
  paper: >
    Modelling and simulation of an harvester head mechanism (ECOMEF project), §2.1-2.2,
    Table 1 (roller diameter 150-350 mm, 24-48 rows, 4/5-5/6 spikes, rotation angle
    0, pi/Nr, 2pi/Nr) and §5 (Kesla 25RH head with 350 mm rollers).
  assumption: >
    headopt assumption, not from a source: a value inside the paper's tested range (or,
    for widths, a plausible roller width for the diameter), to be replaced by measured
    data of an actual roller.
parameters:
  kesla_350:
    diameter: {value: 350 mm, unit: m, citation: paper, description: drum diameter at the spike base}
    width: {value: 220 mm, unit: m, citation: assumption}
    rows: {value: 36, unit: "1", citation: assumption}
    spikes_per_row_odd: {value: 5, unit: "1", citation: assumption}
    spikes_per_row_even: {value: 4, unit: "1", citation: assumption}
    phase: {value: 0 rad, unit: rad, citation: paper}
  r250:
    diameter: {value: 250 mm, unit: m, citation: paper}
    width: {value: 200 mm, unit: m, citation: assumption}
    rows: {value: 30, unit: "1", citation: assumption}
    spikes_per_row_odd: {value: 5, unit: "1", citation: assumption}
    spikes_per_row_even: {value: 4, unit: "1", citation: assumption}
    phase: {value: 0 rad, unit: rad, citation: paper}
  r150:
    diameter: {value: 150 mm, unit: m, citation: paper}
    width: {value: 160 mm, unit: m, citation: assumption}
    rows: {value: 24, unit: "1", citation: paper}
    spikes_per_row_odd: {value: 5, unit: "1", citation: assumption}
    spikes_per_row_even: {value: 4, unit: "1", citation: assumption}
    phase: {value: 0 rad, unit: rad, citation: paper}
extra:
  default_spike: {kesla_350: s22x14, r250: s20x14, r150: s16x14}
