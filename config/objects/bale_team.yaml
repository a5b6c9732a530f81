# The straw bale of bale.yaml, meshed coarser for a four-robot team carry (6 x 4 x 3 hexes, 6 tets each),
# with four grasps at the ends of its long sides (as four robots beside it would hold it: robots on one side
# then stand 1.5 m apart, more than a field carrier is long).
object: bale_team
mesh:
  kind: box
  size: [1.2, 0.8, 0.6]
  divisions: [6, 4, 3]
material:
  young: 1.0e+6
  poisson: 0.3
  density: 160.0
  damping: {alpha: 0.0, beta: 0.01}
mass: consistent
limits:
  von_mises: 12.0e+3   # Pa
  grasp_force: 450.0   # N per grasp
grasps:
  - {name: front_left, point: [0.6, 0.4, 0.0], radius: 0.12}
  - {name: rear_left, point: [-0.6, 0.4, 0.0], radius: 0.12}
  - {name: front_right, point: [0.6, -0.4, 0.0], radius: 0.12}
  - {name: rear_right, point: [-0.6, -0.4, 0.0], radius: 0.12}
integration: {rho_inf: 0.8}
