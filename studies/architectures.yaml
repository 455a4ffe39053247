# One-piece against articulated frame, on the same crooked oaks.
name: architectures
description: >
  The reference one-piece frame against the articulated frame (upper knives, roller set
  and lower knives hinged separately), torque-limited drives, same trees, 4 m/s.
kind: design_comparison
seed: 20261213
parameters: {set: paper_reference}
fidelity: planar
trees: {species: oak, count: 3, sweep_class: "2-4"}
comparison:
  feed_speed: 4 m/s
  cases:
    one_piece: {head: {set: kesla25rh_like}, drive: torque_limited}
    articulated: {head: {set: articulated}, drive: torque_limited}
