# The figures the source paper reports for its reference head on its standard trunk,
# and the manufacturer's figures it quotes. The simulation report sets the simulated
# KPIs beside them; nothing in headopt is tuned to them.
name: paper_figures
description: >
  Reported results of the paper's simulation of the reference (Kesla 25RH-like) head on
  its standard, crooked trunk with ideal speed control of the rollers, and the
  manufacturer's motor and power figures the paper cites.
citations:
  paper_fig16: >
    Modelling and simulation of an harvester head mechanism (ECOMEF project), §4.2,
    Fig. 16b (roller power, ideal speed control).
  paper_fig17: >
    Modelling and simulation of an harvester head mechanism (ECOMEF project), §4.2,
    Fig. 17c (roller torque, ideal speed control).
  paper_text: >
    Modelling and simulation of an harvester head mechanism (ECOMEF project), §4.2
    (text: the head never blocks in a branch for lack of power).
  kesla: >
    Kesla Oyj (2013), Kesla 25RH data sheet, as cited in the paper's §4.2: 2500 N·m per
    roller motor, 75-100 kW installed power.
figures:
  peak_roller_torque_Nm:
    relation: ">"
    value: 5000 N*m
    unit: N*m
    text: "> 5000 N·m (ideal speed control)"
    citation: paper_fig17
  peak_power_kW:
    relation: "~"
    value: 130 kW
    unit: W
    text: about 130 kW
    citation: paper_fig16
  mean_power_kW:
    relation: "~"
    value: 41 kW
    unit: W
    text: about 41 kW
    citation: paper_fig16
  motor_limit_Nm:
    relation: "="
    value: 2500 N*m
    unit: N*m
    text: 2500 N·m per roller (manufacturer)
    citation: kesla
  installed_power_kW:
    relation: "range"
    value: 100 kW
    low: 75 kW
    unit: W
    text: 75-100 kW announced (Kesla 25RH)
    citation: kesla
  blocks:
    relation: "="
    value: 0
    unit: "1"
    text: never blocks in a branch (ideal speed control)
    citation: paper_text
