# Robust design: the same problem, objectives as mean - k sd over the uncertain inputs.
name: robust
description: >
  Robust variant of the design optimisation: c_adh as mean - 1 sd over the spread of the
  admissible stresses (Wood Handbook coefficients of variation), 32 samples.
kind: robust_optimisation
seed: 20261213
parameters: {set: paper_reference}
uncertain:
  stress_perpendicular: {distribution: norm, mean: 22.14 MPa, sd: 6.2 MPa}
  stress_parallel: {distribution: norm, mean: 24.14 MPa, sd: 4.35 MPa}
optimisation: {problem: reference, method: ipopt, robust_measure: mean_minus_k_sd,
               robust_k: 1.0, robust_samples: 32}
