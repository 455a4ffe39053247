# The paper's Fig. 17: the reference head feeds a crooked oak and cuts its branches,
# once with ideal speed control (no torque limit) and once with 2500 N·m per roller.
name: reference_delimbing
description: >
  Reference (Kesla 25RH-like) head, one-piece frame, feeding a crooked oak butt first at
  4 m/s: ideal speed control against torque-limited roller motors.
kind: simulation
seed: 20261213
head: {set: kesla25rh_like}
parameters: {set: paper_reference}
fidelity: planar
trees: {species: oak, count: 1, sweep_class: "2-4"}
simulation:
  feed_speed: 4 m/s
  cases:
    ideal_speed_control: {drive: ideal}
    torque_limited: {drive: torque_limited}
