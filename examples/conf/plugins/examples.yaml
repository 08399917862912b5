# The example plug-ins (examples/): `hydra.searchpath=[file://examples/conf] plugins=examples`.
# Each entry: the registry name, `_target_` the factory returning its spec, and the factory's settings.
lqr:
  _target_: examples.lqr.spec
  horizon: 50            # Riccati steps [-]
  q_theta: 20.0          # weight of the joint-angle error, as the MPCs' Q_z [-]
  q_rate: 0.2            # weight of the joint-rate error [-]
  r: 0.01                # input weight [-]
rate_model:
  _target_: examples.rate_model.spec
  dt: 0.01               # the data's control period [s]
