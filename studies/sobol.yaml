# Which uncertain inputs drive c_adh and the stalls? Sobol indices with bootstrap CIs.
name: sobol
description: >
  Sobol first and total indices of c_adh and of the maximum feed force (analytic model) with respect to the admissible
  stresses and the clamp force, with bootstrap confidence intervals.
kind: sobol
seed: 20261213
parameters: {set: paper_reference}
fidelity: analytic
uncertain:
  stress_perpendicular: {distribution: norm, mean: 22.14 MPa, sd: 6.2 MPa}
  stress_parallel: {distribution: norm, mean: 24.14 MPa, sd: 4.35 MPa}
  clamp_force: {distribution: uniform, low: 4 kN, high: 9 kN}
  trunk_diameter: {distribution: uniform, low: 250 mm, high: 450 mm}
sampler: {method: saltelli, n: 256, bootstrap: 200}
sensitivity:
  model: adhesion
  roller: {width: 200 mm, rows: 24, spikes_per_row_odd: 4, spikes_per_row_even: 5,
           phase: 0 deg, front_cut_angle: 30 deg, back_cut_angle: 60 deg}
  roller_diameter: 350 mm
  spike: {name: 20x14, diameter: 20 mm, height: 14 mm}
outputs: [c_adh, max_feed_force_N]
execution: {workers: 2}
