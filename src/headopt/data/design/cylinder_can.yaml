name: cylinder_can
description: >
  Benchmark with an equality constraint and a closed-form optimum: the closed cylinder
  of volume V with the least surface 2 pi r^2 + 2 pi r h has r = (V / (2 pi))^(1/3) and
  h = 2 r (Lagrange condition 4 pi r + 2 pi h = lambda 2 pi r h, lambda = 2 / r ...).
model: cylinder_can
citations:
  calculus: "Classical isoperimetric exercise; closed form from the Lagrange conditions."
parameters:
  volume: {value: 1 L, unit: m^3, citation: calculus}
variables:
  radius: {lower: 1 cm, upper: 50 cm, reference: 10 cm, unit: m}
  height: {lower: 1 cm, upper: 100 cm, reference: 5 cm, unit: m}
constraints:
  volume: {output: volume, equal: 1 L, unit: m^3, citation: calculus}
objectives:
  surface: {output: surface_area, sense: minimize, scale: 0.01 m^2}
