name: spikes
description: >
  Elliptical feed-roller spike types, designated Phi_s x h_s in millimetres as in the
  source paper (16x14, 20x14, 22x14: the spike types of its gripping tests, taken from
  the range of the roller manufacturer Mense Oy as the paper describes it). Each spike is
  a rod of diameter Phi_s standing h_s proud of the drum, its tip made by two oblique
  plane cuts (headopt.laws.feeding defines the solid). The paper gives no cut angles:
  the angles below are assumptions, labelled so, chosen so that the front face drop
  (Phi_s/2)*tan(front_cut_angle) stays below h_s for every type.
citations:
  paper: >
    Modelling and simulation of an harvester head mechanism (ECOMEF project), §2.1
    (elliptical spikes obtained by two successive oblique cuts in a rod, designation
    Phi_s x h_s in mm, areas computed for the roller range of Mense Oy (2013)) and
    Table 1 (spike types 16x14, 20x14, 22x14 tested).
  assumption: >
    headopt assumption, not from a source: cut angles of the two tip cuts, measured from
    the rod's cross-section plane. Front 30 deg (elliptical face), back 60 deg (bevel
    through the rod axis). Replace with measured angles of the actual studs.
parameters:
  s16x14:
    diameter: {value: 16 mm, unit: m, citation: paper}
    height: {value: 14 mm, unit: m, citation: paper}
    front_cut_angle: {value: 30 deg, unit: rad, citation: assumption}
    back_cut_angle: {value: 60 deg, unit: rad, citation: assumption}
  s20x14:
    diameter: {value: 20 mm, unit: m, citation: paper}
    height: {value: 14 mm, unit: m, citation: paper}
    front_cut_angle: {value: 30 deg, unit: rad, citation: assumption}
    back_cut_angle: {value: 60 deg, unit: rad, citation: assumption}
  s22x14:
    diameter: {value: 22 mm, unit: m, citation: paper}
    height: {value: 14 mm, unit: m, citation: paper}
    front_cut_angle: {value: 30 deg, unit: rad, citation: assumption}
    back_cut_angle: {value: 60 deg, unit: rad, citation: assumption}
