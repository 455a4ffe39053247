name: paper_reference
description: >
  Mean admissible stresses of the roller/trunk contact and the cutting coefficients of
  the delimbing law, as published in the source paper (oak, green).
citations:
  paper: >
    Modelling and simulation of an harvester head mechanism (ECOMEF project), §2.2 and
    Table 2. Mean values only; the paper publishes no spread and no raw data.
  wood_handbook: >
    Kretschmann, D. E. (2010). Mechanical properties of wood. In Wood Handbook,
    FPL-GTR-190, USDA Forest Service, Forest Products Laboratory, Table 5-3a.
parameters:
  stress_perpendicular:
    value: 22.14 MPa
    unit: Pa
    citation: paper
    description: mean admissible stress in the gripping direction, perpendicular to fibres (sigma_perp)
  stress_parallel:
    value: 24.14 MPa
    unit: Pa
    citation: paper
    description: mean admissible stress in the feeding direction, parallel to fibres (sigma_par)
  cutting_coefficient_x:
    value: 7.76 N/mm^2
    unit: Pa
    citation: paper
    description: k_Sx, multiplies A_xeq (friction on rake and clearance faces)
  cutting_coefficient_z:
    value: 182.09 N/mm^2
    unit: Pa
    citation: paper
    description: k_Sz, multiplies A_zeq (edge effect normal to the feed)
  cutting_coefficient_edge:
    value: 85.27 N/mm
    unit: N/m
    citation: paper
    description: >
      k_L, multiplies L_eq (fibre incision at the edge). The paper prints N/mm^2;
      since k_L multiplies a length its unit is force per length.
  reference_moisture_ratio:
    value: 0.8
    unit: "1"
    citation: wood_handbook
    description: >
      Moisture content (dry basis) at which Table 2 is taken to hold: green oak,
      above the fibre saturation point. An assumption: the paper states that the k's
      depend on moisture but not the moisture of its tests.
