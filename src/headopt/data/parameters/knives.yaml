name: knives
description: >
  Two delimbing knives for headopt.laws.delimbing.KnifeGeometry.from_params: a plain
  wedge knife and a ribbed knife (the paper's design rule: lower A_zeq). The paper gives
  the angle notation (Fig. 12, alpha + beta + gamma = 90 deg) but no dimensions of its
  knives, so every number here is an ASSUMPTION (citation key "assumption"), chosen as
  plausible for a harvester delimbing knife; change them per design. Rib fields: pitch
  and width along the edge, rib_thickness = total blade thickness across a rib (web
  thickness is "thickness"). A plain knife has no rib fields (they default to 0).
  Bending (headopt.laws.strength): the blade is the thin lip of the knife, a cantilever
  of free length "length" and width "width" from the stiff knife body to the edge. With
  the whole cutting force taken normal to the lip (conservative) a 40 mm branch at 45 deg
  (peak F about 69 kN plain, 49 kN ribbed, Table 2 k's) stresses the plain lip to about
  650 MPa and the ribbed one to about 1150 MPa: the shipped ribbed knife cuts with less
  force but is the weaker blade, the trade-off of the paper's design rule.
citations:
  paper: >
    Modelling and simulation of an harvester head mechanism (ECOMEF project), §3,
    Fig. 12 (cutting angles, alpha + beta + gamma = 90 deg), ribbed knife design rule
    (reduce A_zeq), Refs. [8], [9].
  assumption: >
    headopt modelling assumption: plausible dimensions of a harvester delimbing knife
    (hardened steel plate, single bevel), not taken from a datasheet. The ribbed knife
    keeps the plain knife's edge (same angles, rib_thickness = plain thickness) and thins
    the web between ribs.
parameters:
  plain_knife:
    clearance_angle: {value: 10 deg, unit: rad, citation: assumption}
    sharpness_angle: {value: 30 deg, unit: rad, citation: assumption}
    rake_angle: {value: 50 deg, unit: rad, citation: assumption, description: 90 deg - alpha - beta (paper Fig. 12)}
    implantation_angle: {value: 0 deg, unit: rad, citation: assumption}
    oblique_angle: {value: 0 deg, unit: rad, citation: assumption}
    thickness: {value: 8 mm, unit: m, citation: assumption}
    width: {value: 200 mm, unit: m, citation: assumption, description: width of the blade lip along the edge that carries the load (bending)}
    length: {value: 20 mm, unit: m, citation: assumption, description: free length of the thin blade lip from the stiff knife body to the edge (bending lever arm)}
  ribbed_knife:
    clearance_angle: {value: 10 deg, unit: rad, citation: assumption}
    sharpness_angle: {value: 30 deg, unit: rad, citation: assumption}
    rake_angle: {value: 50 deg, unit: rad, citation: assumption}
    implantation_angle: {value: 0 deg, unit: rad, citation: assumption}
    oblique_angle: {value: 0 deg, unit: rad, citation: assumption}
    thickness: {value: 4 mm, unit: m, citation: assumption, description: web thickness between ribs}
    rib_pitch: {value: 20 mm, unit: m, citation: assumption}
    rib_width: {value: 6 mm, unit: m, citation: assumption}
    rib_thickness: {value: 8 mm, unit: m, citation: assumption, description: total thickness across a rib}
    width: {value: 200 mm, unit: m, citation: assumption, description: as plain_knife}
    length: {value: 20 mm, unit: m, citation: assumption, description: as plain_knife}
