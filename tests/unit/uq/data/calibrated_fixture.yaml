# Test fixture in the exact format of src/headopt/data/parameters/calibrated_oak.yaml (see
# docs/ARCHITECTURE.md, "Calibrated parameter set"). GENERATED for the UQ tests, not a
# calibration result: the means are the paper's (Table 2, §2.2); the spreads and the
# correlations of the k's are invented (correlation -0.6 between k_Sx and k_Sz, +0.4
# between k_Sx and k_L, -0.3 between k_Sz and k_L; CoVs 0.28, 0.18, 0.12, 0.10, 0.15) so
# that the joint sampling has non-trivial off-diagonal terms to reproduce. Each quantity
# carries its population spread and, separately, the uncertainty of its mean (standard
# errors invented as spread / sqrt(n); for the k's the population covariance / 64).
name: calibrated_fixture
description: UQ test fixture in the calibrated-set format (generated, not measured).
generated: {by: "hand-written test fixture (tests/unit/uq)", seed: 0, note: "invented spreads"}
citations:
  paper: Modelling and simulation of an harvester head mechanism (ECOMEF), §2.2 and Table 2.
parameters:
  stress_perpendicular: {value: 22.14 MPa, unit: Pa, citation: paper}
  stress_parallel: {value: 24.14 MPa, unit: Pa, citation: paper}
  cutting_coefficient_x: {value: 7.76 N/mm^2, unit: Pa, citation: paper}
  cutting_coefficient_z: {value: 182.09 N/mm^2, unit: Pa, citation: paper}
  cutting_coefficient_edge: {value: 85.27 N/mm, unit: N/m, citation: paper}
  reference_moisture_ratio: {value: 0.8, unit: "1", citation: paper}
extra:
  distributions:
    stress_perpendicular: {family: lognorm, parameters: {s: 0.2747, loc: 0.0, scale: 2.1327e7},
                           unit: Pa, aic: 1.0, ks_pvalue: 0.5, n: 288, mean: 2.214e7,
                           ci95: {s: [0.25, 0.30], scale: [2.1e7, 2.2e7]},
                           mean_uncertainty: {se: 3.653e5, ci95: [2.142e7, 2.286e7]}}
    stress_parallel: {family: norm, parameters: {loc: 2.414e7, scale: 4.345e6}, unit: Pa,
                      aic: 1.0, ks_pvalue: 0.5, n: 288, mean: 2.414e7,
                      mean_uncertainty: {se: 2.560e5}}
  cutting_coefficients:
    names: [cutting_coefficient_x, cutting_coefficient_z, cutting_coefficient_edge]
    mean: [7.76e6, 1.8209e8, 8.527e4]
    units: [Pa, Pa, N/m]
    population_spread:
      # sd = (0.12, 0.10, 0.15) x mean = (9.312e5, 1.8209e7, 1.27905e4)
      covariance:
        - [8.6713344e11, -1.01737325e13, 4.76420544e9]
        - [-1.01737325e13, 3.31567681e14, -6.98706644e10]
        - [4.76420544e9, -6.98706644e10, 1.6359689e8]
    mean_uncertainty:
      # the population covariance / 64 (64 curves)
      covariance:
        - [1.35489600e10, -1.58964570e11, 7.44407100e7]
        - [-1.58964570e11, 5.18074502e12, -1.09172913e9]
        - [7.44407100e7, -1.09172913e9, 2.55620141e6]
    moisture_model: {kind: wood_handbook_eq_5_3, reference_moisture_ratio: 0.8}
  moisture_ratio: {family: uniform, parameters: {loc: 0.5, scale: 0.6}, unit: "1", mean: 0.8,
                   mean_uncertainty: {se: 0.0217}}
