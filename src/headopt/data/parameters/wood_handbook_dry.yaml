name: wood_handbook_dry
description: >
  Clear-wood mechanical properties at 12 % moisture content: the 12 % row of
  Wood Handbook Table 5-3a (SI units) for the species of wood_handbook_green. With the
  green row they feed the moisture adjustment P = P12 (P12/Pg)^((12-M)/(Mp-12))
  (Eq. 5-3, headopt.laws.wood). Specific gravity here is on oven-dry mass and volume
  at 12 % moisture.
citations:
  wh_5_3a_dry: >
    Kretschmann, D. E. (2010). Mechanical properties of wood. Wood Handbook, General
    Technical Report FPL-GTR-190, USDA Forest Service, Forest Products Laboratory,
    Madison, WI. Table 5-3a (SI units), row "12%" of each species. Also FPL-GTR-282 (2021).
parameters:
  species:
    white_oak:
      specific_gravity: {value: 0.68, unit: '1', citation: wh_5_3a_dry}
      modulus_of_rupture: {value: 105 MPa, unit: Pa, citation: wh_5_3a_dry}
      modulus_of_elasticity: {value: 12.3 GPa, unit: Pa, citation: wh_5_3a_dry}
      compression_parallel: {value: 51.3 MPa, unit: Pa, citation: wh_5_3a_dry}
      compression_perpendicular: {value: 7.4 MPa, unit: Pa, citation: wh_5_3a_dry, description: proportional limit}
      shear_parallel: {value: 13.8 MPa, unit: Pa, citation: wh_5_3a_dry}
    northern_red_oak:
      specific_gravity: {value: 0.63, unit: '1', citation: wh_5_3a_dry}
      modulus_of_rupture: {value: 99 MPa, unit: Pa, citation: wh_5_3a_dry}
      modulus_of_elasticity: {value: 12.5 GPa, unit: Pa, citation: wh_5_3a_dry}
      compression_parallel: {value: 46.6 MPa, unit: Pa, citation: wh_5_3a_dry}
      compression_perpendicular: {value: 7.0 MPa, unit: Pa, citation: wh_5_3a_dry, description: proportional limit}
      shear_parallel: {value: 12.3 MPa, unit: Pa, citation: wh_5_3a_dry}
    american_beech:
      specific_gravity: {value: 0.64, unit: '1', citation: wh_5_3a_dry}
      modulus_of_rupture: {value: 103 MPa, unit: Pa, citation: wh_5_3a_dry}
      modulus_of_elasticity: {value: 11.9 GPa, unit: Pa, citation: wh_5_3a_dry}
      compression_parallel: {value: 50.3 MPa, unit: Pa, citation: wh_5_3a_dry}
      compression_perpendicular: {value: 7.0 MPa, unit: Pa, citation: wh_5_3a_dry, description: proportional limit}
      shear_parallel: {value: 13.9 MPa, unit: Pa, citation: wh_5_3a_dry}
    sugar_maple:
      specific_gravity: {value: 0.63, unit: '1', citation: wh_5_3a_dry}
      modulus_of_rupture: {value: 109 MPa, unit: Pa, citation: wh_5_3a_dry}
      modulus_of_elasticity: {value: 12.6 GPa, unit: Pa, citation: wh_5_3a_dry}
      compression_parallel: {value: 54.0 MPa, unit: Pa, citation: wh_5_3a_dry}
      compression_perpendicular: {value: 10.1 MPa, unit: Pa, citation: wh_5_3a_dry, description: proportional limit}
      shear_parallel: {value: 16.1 MPa, unit: Pa, citation: wh_5_3a_dry}
    white_ash:
      specific_gravity: {value: 0.60, unit: '1', citation: wh_5_3a_dry}
      modulus_of_rupture: {value: 106 MPa, unit: Pa, citation: wh_5_3a_dry}
      modulus_of_elasticity: {value: 12.0 GPa, unit: Pa, citation: wh_5_3a_dry}
      compression_parallel: {value: 51.1 MPa, unit: Pa, citation: wh_5_3a_dry}
      compression_perpendicular: {value: 8.0 MPa, unit: Pa, citation: wh_5_3a_dry, description: proportional limit}
      shear_parallel: {value: 13.2 MPa, unit: Pa, citation: wh_5_3a_dry}
    black_cherry:
      specific_gravity: {value: 0.50, unit: '1', citation: wh_5_3a_dry}
      modulus_of_rupture: {value: 85 MPa, unit: Pa, citation: wh_5_3a_dry}
      modulus_of_elasticity: {value: 10.3 GPa, unit: Pa, citation: wh_5_3a_dry}
      compression_parallel: {value: 49.0 MPa, unit: Pa, citation: wh_5_3a_dry}
      compression_perpendicular: {value: 4.8 MPa, unit: Pa, citation: wh_5_3a_dry, description: proportional limit}
      shear_parallel: {value: 11.7 MPa, unit: Pa, citation: wh_5_3a_dry}
    yellow_poplar:
      specific_gravity: {value: 0.42, unit: '1', citation: wh_5_3a_dry}
      modulus_of_rupture: {value: 70 MPa, unit: Pa, citation: wh_5_3a_dry}
      modulus_of_elasticity: {value: 10.9 GPa, unit: Pa, citation: wh_5_3a_dry}
      compression_parallel: {value: 38.2 MPa, unit: Pa, citation: wh_5_3a_dry}
      compression_perpendicular: {value: 3.4 MPa, unit: Pa, citation: wh_5_3a_dry, description: proportional limit}
      shear_parallel: {value: 8.2 MPa, unit: Pa, citation: wh_5_3a_dry}
