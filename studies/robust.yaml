# Robust design: the same problem, the objective as mean - k sd over uncertain scenarios.
#   headopt run studies/robust.yaml   ->  reports/robust/
name: robust
description: >
  Robust variant of the harvester-head design optimisation: the traction margin as
  mean - 1 sd over 64 scenarios of the admissible stresses and cutting coefficients
  (drawn from the calibrated oak set, itself fitted to GENERATED stand-in records), the
  design trunk diameter and the branch population (sample average approximation), with
  the chance constraint checked on a fresh sample.
kind: robust_optimisation
seed: 20261213
parameters: {set: paper_reference}
optimisation: {problem: harvester_head, method: ipopt, robust_measure: mean_minus_k_sd,
               robust_k: 1.0, robust_samples: 64}
