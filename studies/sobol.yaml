# Which uncertain inputs drive c_adh and the stalls? Sobol indices with bootstrap CIs.
name: sobol
description: >
  Sobol first and total indices of c_adh (analytic model) with respect to the admissible
  stresses and the clamp force, with bootstrap confidence intervals.
kind: sobol
seed: 20261213
parameters: {set: paper_reference}
fidelity: analytic
uncertain:
  stress_perpendicular: {distribution: norm, mean: 22.14 MPa, sd: 6.2 MPa}
  stress_parallel: {distribution: norm, mean: 24.14 MPa, sd: 4.35 MPa}
  clamp_force: {distribution: uniform, low: 15 kN, high: 25 kN}
  trunk_diameter: {distribution: uniform, low: 250 mm, high: 450 mm}
sampler: {method: saltelli, n: 256, bootstrap: 200}
sensitivity: {model: adhesion}
outputs: [c_adh, stall]
execution: {workers: 2}
