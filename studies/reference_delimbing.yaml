# The paper's Fig. 17: the reference head feeds a crooked oak and cuts its branches,
# once with ideal speed control (no torque limit) and once with 2500 N·m per roller.
#   headopt run studies/reference_delimbing.yaml   ->  reports/reference_delimbing/
name: reference_delimbing
description: >
  Reference (Kesla 25RH-like) head, one-piece frame, feeding a generated crooked oak
  (sweep class 2-4 cm/m) butt first at 4 m/s: ideal speed control of the rollers against
  torque-limited roller motors (2500 N·m per roller), planar multibody model.
kind: simulation
seed: 20261213
head: {set: kesla25rh_like}
parameters: {set: paper_reference}
fidelity: planar
trees: {species: oak, count: 1, sweep_class: "2-4", levels: 2}
simulation:
  feed_speed: 4 m/s
  cases:
    ideal_speed_control: {drive: ideal}
    torque_limited: {drive: torque_limited}
