# The seed's MPPI (Table I), contact-aware sampling and QP (Table II), costs (section E).
defaults:
  - mppi_schema
  - _self_

name: default
n_particles: 100
horizon: 8
dt: 0.025
temperature: 1.0
execute: 2
sampling:
  name: contact_aware
  sigma_force: 1.0
  sigma_null: 0.7
  sigma_min: 0.1
  f_min: 2.0
  f_sat: 30.0
  eps: 1.0e-4
safety:
  enabled: true
  f_safe: 20.0
  k_max: 6
  v_sep: 0.05
  eps: 1.0e-4
costs:
  gamma: 0.98
  infeasible_factor: 1000.0
