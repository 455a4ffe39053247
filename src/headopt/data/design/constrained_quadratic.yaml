name: constrained_quadratic
description: >
  Benchmark with a closed-form optimum: minimise (x1 - 1)^2 + (x2 - 2.5)^2 subject to
  x1 - 2 x2 >= -2, x1 + 2 x2 <= 6, -x1 + 2 x2 <= 2, x >= 0. The unconstrained minimum
  (1, 2.5) violates the first constraint; projecting it onto x1 - 2 x2 = -2 gives
  the optimum (1.4, 1.7) with objective 0.8, where g3 is also (weakly) active with a
  zero multiplier.
model: constrained_quadratic
citations:
  scipy: "scipy.optimize tutorial, constrained minimisation example (SLSQP)."
variables:
  x1: {lower: 0, upper: 10, reference: 2, unit: "1"}
  x2: {lower: 0, upper: 10, reference: 0, unit: "1"}
constraints:
  g1: {output: g1, lower: -2, citation: scipy}
  g2: {output: g2, upper: 6, citation: scipy}
  g3: {output: g3, upper: 2, citation: scipy}
objectives:
  objective: {output: objective, sense: minimize}
