# A square timber log (the tipping scenario): L = 2.0 m, 0.12 m x 0.12 m, E = 10 GPa, nu = 0.3,
# rho = 650 kg/m^3 -> 18.7 kg.  Limits: 600 N per grasp (a clamping gripper), 5 MPa equivalent stress.
object: log
mesh:
  kind: beam
  length: 2.0
  elements: 40
  axis: x
  section: {shape: rectangle, width: 0.12, height: 0.12}
material:
  young: 10.0e9
  poisson: 0.3
  density: 650.0
  damping: {alpha: 0.0, beta: 1.0e-4}
mass: consistent
limits:
  von_mises: 5.0e6
  grasp_force: 600.0
grasps:              # asymmetric: 0.2 m from the left end, 0.6 m from the right end
  - {name: left, point: [-0.8, 0.0, 0.0], radius: 0.026}
  - {name: right, point: [0.4, 0.0, 0.0], radius: 0.026}
integration: {rho_inf: 0.8}
