# Design optimisation: the Pareto front of c_adh against the cutting load.
#   headopt run studies/optimise.yaml   ->  reports/optimise/
name: optimise
description: >
  Spike geometry, roller diameter and knife ribs of the harvester-head design problem
  (data/design/harvester_head.yaml) tuned to maximise c_adh while minimising the cutting
  load, under torque, clamp, penetration and strength limits (IPOPT with exact CasADi
  derivatives); the Pareto front by epsilon-constraint with the reference head's point
  beside it.
kind: optimisation
seed: 20261213
parameters: {set: paper_reference}
optimisation: {problem: harvester_head, method: ipopt, pareto_points: 8}
