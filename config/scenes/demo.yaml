# A baseball thrown through a framed 1 m window; the shards fall onto the floor.
# Schema: src/glass_sim_node/glass_sim_node/scene.py (SI units, world frame Z up).
world:
  gravity: [0.0, 0.0, -9.81]
  physics_rate: 240          # Hz
  substeps: 1
  solver_iterations: 30
  ground: true
  ground_height: 0.0         # m
  duration: 2.5              # s of sim time
  seed: 7
panes:
  - id: window
    size: [1.0, 1.0]         # m, the pane's local XY; rpy turns it upright, normal along world -Y/+Y
    thickness: 0.006         # m
    material: annealed_soda_lime
    pose: {position: [0.0, 0.0, 1.3], rpy: [1.5707963, 0.0, 0.0]}
    framed: true
impactors:
  - id: baseball
    shape: sphere
    radius: 0.0366           # m
    mass: 0.145              # kg
    pose: {position: [0.08, -1.5, 1.25]}
    velocity: [0.0, 30.0, 1.2]   # m/s, about 67 mph
static:
  # the frame: four bars just outside the pane's edge
  - {id: frame_top, shape: box, size: [1.12, 0.06, 0.06], pose: {position: [0.0, 0.0, 1.83]}}
  - {id: frame_bottom, shape: box, size: [1.12, 0.06, 0.06], pose: {position: [0.0, 0.0, 0.77]}}
  - {id: frame_left, shape: box, size: [0.06, 0.06, 1.0], pose: {position: [-0.53, 0.0, 1.3]}}
  - {id: frame_right, shape: box, size: [0.06, 0.06, 1.0], pose: {position: [0.53, 0.0, 1.3]}}
