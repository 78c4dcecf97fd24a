# Equal-peak tuning of a classical TVA (configs/models/tva_sdof.yaml): the absorber's stiffness
# and damping that minimise the largest magnification of the undamped primary over 5-30 Hz.
# Den Hartog's fixed-point optimum for mu = 0.05: frequency ratio 1/(1 + mu) (k = 453.51 Nm/rad),
# damping c / (2 J2 w1) = sqrt(3 mu / (8 (1 + mu)^3)) (c = 1.2727 Nm s/rad); the exact minimax
# optimum (Nishihara & Asami 2002) lies 0.002 % and 0.23 % from them.
model: ../models/tva_sdof.yaml
parameters:
  - {path: absorber.stiffness, lower: 200 Nm/rad, upper: 800 Nm/rad, scale: log, tolerance: 2 %}
  - {path: absorber.damping, lower: 0.2 Nm s/rad, upper: 10 Nm s/rad, scale: log, tolerance: 10 %}
objective:
  kind: peak
  band: [5 Hz, 30 Hz]
