# The reference head on random as-harvested oaks, with uncertain wood and feed speed:
# how often does a stem stall, and how much energy and time does delimbing take?
#   headopt run studies/monte_carlo.yaml   ->  reports/monte_carlo/
name: monte_carlo
description: >
  Monte Carlo of the reference head (two 2500 N·m roller motors, torque-limited drive) in
  the reduced simulator, one new as-harvested oak per sample (the oak preset's stems,
  topped and bucked into logs as a cut-to-length harvester does it). Each sample also
  draws the wood's strength perpendicular to the grain (lognormal of the calibrated mean
  and sd), its strength along the grain and the cutting coefficients jointly from the
  calibrated oak set (fitted to GENERATED stand-in test records), and a feed speed across
  the working range of 3-7 m/s. Reported: the distribution of each KPI, the mean's
  interval, the share of stems whose first attack stalls and the share the
  head cannot process after its re-attacks (the head file's processing block: back-off
  and attempts), each with its Wilson interval; the study's P(stall) is the latter
  (stall_outcome).
kind: monte_carlo
seed: 20261223
head: {set: kesla25rh_like}
parameters: {set: paper_reference}
fidelity: reduced
trees: {species: oak, harvest: true}
uncertain:
  stress_perpendicular: {distribution: lognorm, mean: 22.12 MPa, sd: 6.30 MPa}
  stress_parallel: {distribution: calibrated, parameter_set: calibrated_oak}
  cutting_coefficients: {distribution: calibrated, parameter_set: calibrated_oak}
  feed_speed: {distribution: uniform, low: 3 m/s, high: 7 m/s}
sampler: {method: lhs, n: 256}
sensitivity: {model: simulator, drive: torque_limited}
stall_outcome: cannot_process
outputs: [stalls, first_attack_stall, cannot_process, attempts, reattack_time_s,
          branches_uncut, energy_per_metre_kJ_m, delimbing_time_s, time_per_metre_s_m,
          mean_power_kW, peak_roller_torque_Nm]
execution: {workers: 2}
