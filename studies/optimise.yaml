# Design optimisation: the Pareto front of c_adh against the cutting load.
name: optimise
description: >
  Spike geometry, roller diameter and knife ribs tuned to maximise c_adh while
  minimising the cutting load, under torque, clamp, penetration and strength limits;
  the Pareto front by epsilon-constraint with the reference head's point on it.
kind: optimisation
seed: 20261213
parameters: {set: paper_reference}
optimisation: {problem: reference, method: ipopt, pareto_points: 8}
