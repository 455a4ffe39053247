# One-piece against articulated frame, on the same crooked oaks.
#   headopt run studies/architectures.yaml   ->  reports/architectures/
name: architectures
description: >
  The reference one-piece frame against the articulated frame (upper knives, roller set
  and lower knives hinged separately), torque-limited drives (2500 N·m per roller), the
  same four generated oaks of sweep class 2-4 cm/m, 4 m/s, planar model. Differences are
  paired by tree, with 95 % confidence intervals.
kind: design_comparison
seed: 20261213
parameters: {set: paper_reference}
fidelity: planar
trees: {species: oak, count: 4, sweep_class: "2-4", levels: 2}
comparison:
  feed_speed: 4 m/s
  baseline: one_piece
  cases:
    one_piece: {head: {set: kesla25rh_like}, drive: torque_limited}
    articulated: {head: {set: articulated}, drive: torque_limited}
execution: {workers: 2}
