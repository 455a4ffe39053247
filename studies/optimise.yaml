# Design optimisation: the Pareto front of c_adh against the cutting load.
#   headopt run studies/optimise.yaml   ->  reports/optimise/
name: optimise
description: >
  Spike geometry, roller diameter and knife ribs of the harvester-head design problem
  (src/headopt/data/design/harvester_head.yaml) tuned to maximise c_adh while minimising the cutting
  load, under torque, clamp, penetration and strength limits (IPOPT with exact CasADi
  derivatives); the Pareto front by epsilon-constraint with the reference head's point
  beside it.
kind: optimisation
seed: 20261213
optimisation: {problem: harvester_head, method: ipopt, pareto_points: 8}
# Simulated design step (CMA-ES, reduced model) from the closed-form optimum: P(stall),
# energy per metre and delimbing time on 32 as-harvested oaks, the same trees for every
# candidate (common random numbers), under the design problem's constraints. Budget: two
# CMA-ES runs of 8 generations (the restart doubles the population, IPOP), as many runs
# as 12 generations on 64 trees. The best candidate is accepted only if it beats the
# start on 64 fresh oaks (another seed; paired interval of the objective below zero) in
# the planar model at 0.25 ms, the verification's fidelity. The reduced model ranks head
# designs as the planar model does (Spearman 0.99 on the first-attack share, 0.97 on the
# cannot-process share, over 16 designs on 48 stems: bench/rank_agreement.py,
# docs/optimisation.md); the re-test guards the winner's own numbers.
simulated_design:
  trees: 32
  species: oak
  generations: 8
  restarts: 1
  retest_trees: 64
  retest_fidelity: planar
  retest_dt: 0.25 ms
  objective: {energy_per_metre_kJ_m: 1.0, delimbing_time_per_metre_s_m: 1.0,
             stall_probability: 1.0}
  stall_limit: 0.05
# Verification: the reference head and the final design on 64 fresh held-out oaks in the
# planar model, each stem with its own draw of the calibrated wood spread (the same draws
# for both designs); "confirmed": the optimum's cannot-process share has a one-sided 95 %
# Clopper-Pearson upper bound <= the stall limit (0.05) and none of these targets got
# worse (peak roller torque is reported but sits at the drive's 2,500 N*m limit in both
# designs, so it is not a target).
verification:
  # time per metre fed, not per stem: a stall ends a stem's feed early, so a head
  # that stalls less feeds further and takes longer per stem (delimbing_time_s is reported)
  targets: [stall_probability, energy_per_metre_kJ_m, delimbing_time_per_metre_s_m]
  trees: 64
  fidelity: planar
  # the planar model's default step, written out (see studies/reference_delimbing.yaml)
  dt: 0.25 ms
execution: {workers: 2}
