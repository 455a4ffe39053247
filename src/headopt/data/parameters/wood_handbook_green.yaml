name: wood_handbook_green
description: >
  Green-wood mechanical properties of North-American hardwoods, their coefficients of
  variation, and the fibre saturation points used by the moisture adjustment (Eq. 5-3).
citations:
  wh_5_3a: >
    Kretschmann, D. E. (2010). Mechanical properties of wood. Wood Handbook, General
    Technical Report FPL-GTR-190, USDA Forest Service, Forest Products Laboratory,
    Madison, WI. Table 5-3a (green, SI units). Also FPL-GTR-282 (2021).
  wh_5_6: >
    Kretschmann (2010), Wood Handbook FPL-GTR-190, Table 5-6: average coefficients of
    variation for some mechanical properties of clear wood.
  wh_5_13: >
    Kretschmann (2010), Wood Handbook FPL-GTR-190, Table 5-13 and Eq. 5-3: moisture
    content at which properties change (Mp); 25 % where a species is not listed.
  paper: >
    Modelling and simulation of an harvester head mechanism (ECOMEF), §2.2: sigma_par
    24.14 MPa close to 24.4 MPa for green Quercus michauxii.
parameters:
  species:
    white_oak:
      specific_gravity: {value: 0.6, unit: '1', citation: wh_5_3a}
      modulus_of_rupture: {value: 57 MPa, unit: Pa, citation: wh_5_3a}
      modulus_of_elasticity: {value: 8.6 GPa, unit: Pa, citation: wh_5_3a}
      compression_parallel: {value: 24.5 MPa, unit: Pa, citation: wh_5_3a}
      compression_perpendicular: {value: 4.6 MPa, unit: Pa, citation: wh_5_3a, description: proportional limit}
      shear_parallel: {value: 8.6 MPa, unit: Pa, citation: wh_5_3a}
      fibre_saturation_moisture: {value: 0.25, unit: '1', citation: wh_5_13}
    northern_red_oak:
      specific_gravity: {value: 0.56, unit: '1', citation: wh_5_3a}
      modulus_of_rupture: {value: 57 MPa, unit: Pa, citation: wh_5_3a}
      modulus_of_elasticity: {value: 9.3 GPa, unit: Pa, citation: wh_5_3a}
      compression_parallel: {value: 23.7 MPa, unit: Pa, citation: wh_5_3a}
      compression_perpendicular: {value: 4.2 MPa, unit: Pa, citation: wh_5_3a, description: proportional limit}
      shear_parallel: {value: 8.3 MPa, unit: Pa, citation: wh_5_3a}
      fibre_saturation_moisture: {value: 0.25, unit: '1', citation: wh_5_13}
    american_beech:
      specific_gravity: {value: 0.56, unit: '1', citation: wh_5_3a}
      modulus_of_rupture: {value: 59 MPa, unit: Pa, citation: wh_5_3a}
      modulus_of_elasticity: {value: 9.5 GPa, unit: Pa, citation: wh_5_3a}
      compression_parallel: {value: 24.5 MPa, unit: Pa, citation: wh_5_3a}
      compression_perpendicular: {value: 3.7 MPa, unit: Pa, citation: wh_5_3a, description: proportional limit}
      shear_parallel: {value: 8.9 MPa, unit: Pa, citation: wh_5_3a}
      fibre_saturation_moisture: {value: 0.25, unit: '1', citation: wh_5_13}
    sugar_maple:
      specific_gravity: {value: 0.56, unit: '1', citation: wh_5_3a}
      modulus_of_rupture: {value: 65 MPa, unit: Pa, citation: wh_5_3a}
      modulus_of_elasticity: {value: 10.7 GPa, unit: Pa, citation: wh_5_3a}
      compression_parallel: {value: 27.7 MPa, unit: Pa, citation: wh_5_3a}
      compression_perpendicular: {value: 4.4 MPa, unit: Pa, citation: wh_5_3a, description: proportional limit}
      shear_parallel: {value: 10.1 MPa, unit: Pa, citation: wh_5_3a}
      fibre_saturation_moisture: {value: 0.25, unit: '1', citation: wh_5_13}
    white_ash:
      specific_gravity: {value: 0.55, unit: '1', citation: wh_5_3a}
      modulus_of_rupture: {value: 66 MPa, unit: Pa, citation: wh_5_3a}
      modulus_of_elasticity: {value: 9.9 GPa, unit: Pa, citation: wh_5_3a}
      compression_parallel: {value: 27.5 MPa, unit: Pa, citation: wh_5_3a}
      compression_perpendicular: {value: 4.6 MPa, unit: Pa, citation: wh_5_3a, description: proportional limit}
      shear_parallel: {value: 9.3 MPa, unit: Pa, citation: wh_5_3a}
      fibre_saturation_moisture: {value: 0.24, unit: '1', citation: wh_5_13}
    black_cherry:
      specific_gravity: {value: 0.47, unit: '1', citation: wh_5_3a}
      modulus_of_rupture: {value: 55 MPa, unit: Pa, citation: wh_5_3a}
      modulus_of_elasticity: {value: 9.0 GPa, unit: Pa, citation: wh_5_3a}
      compression_parallel: {value: 24.4 MPa, unit: Pa, citation: wh_5_3a}
      compression_perpendicular: {value: 2.5 MPa, unit: Pa, citation: wh_5_3a, description: proportional limit}
      shear_parallel: {value: 7.8 MPa, unit: Pa, citation: wh_5_3a}
      fibre_saturation_moisture: {value: 0.25, unit: '1', citation: wh_5_13}
    yellow_poplar:
      specific_gravity: {value: 0.4, unit: '1', citation: wh_5_3a}
      modulus_of_rupture: {value: 41 MPa, unit: Pa, citation: wh_5_3a}
      modulus_of_elasticity: {value: 8.4 GPa, unit: Pa, citation: wh_5_3a}
      compression_parallel: {value: 18.3 MPa, unit: Pa, citation: wh_5_3a}
      compression_perpendicular: {value: 1.9 MPa, unit: Pa, citation: wh_5_3a, description: proportional limit}
      shear_parallel: {value: 5.4 MPa, unit: Pa, citation: wh_5_3a}
      fibre_saturation_moisture: {value: 0.25, unit: '1', citation: wh_5_13}
    swamp_chestnut_oak:
      compression_parallel: {value: 24.4 MPa, unit: Pa, citation: paper}
  coefficient_of_variation:
    modulus_of_rupture: {value: 0.16, unit: '1', citation: wh_5_6}
    modulus_of_elasticity: {value: 0.22, unit: '1', citation: wh_5_6}
    compression_parallel: {value: 0.18, unit: '1', citation: wh_5_6}
    compression_perpendicular: {value: 0.28, unit: '1', citation: wh_5_6}
    shear_parallel: {value: 0.14, unit: '1', citation: wh_5_6}
    specific_gravity: {value: 0.10, unit: '1', citation: wh_5_6}
  fresh_oak_density: {value: 1080 kg/m^3, unit: kg/m^3, citation: wh_5_3a, description: 'green density = SG x 1000 x (1 + MC); about 1080 kg/m3 for fresh oak'}
