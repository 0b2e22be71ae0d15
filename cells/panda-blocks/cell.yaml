# The panda-blocks cell: a simulated Franka Panda with a wrist camera and ten toy blocks.
# Every field is documented in docs/cell-yaml.md. Units: metres, seconds, radians unless the
# name says otherwise. Frame: the robot base, x forward, y left, z up; the table top is z = 0.
v: 1
id: panda-blocks
description: Franka Panda (MuJoCo) with a wrist camera, ten toy blocks and two bins

zenoh:
  mode: peer                      # peer: host and cell talk directly; client: through a router
  listen: [tcp/127.0.0.1:7447]    # where the cell listens
  connect: []                     # where to connect (the host connects to the cell's listen)
  multicast_scouting: false

camera:
  name: wrist
  width: 640
  height: 480
  fx: 617.16                      # fovy 42.5 deg, as a RealSense D435 colour stream at 640x480
  fy: 617.16
  cx: 319.5                       # pixel (0, 0) is the centre of the top-left pixel
  cy: 239.5
  rate_hz: 30

table:
  height: 0.0

hover_height: 0.35                # tool centre point above the table when a frame is taken

workspace:                        # the tool centre point stays inside this box
  x: [0.25, 0.75]
  y: [-0.5, 0.5]
  z: [0.004, 0.65]

limits:
  linear_speed: 0.25              # m/s, collaborative speed
  angular_speed: 1.0              # rad/s about the vertical
  linear_accel: 1.5               # m/s^2
  angular_accel: 6.0              # rad/s^2
  stop_accel: 5.0                 # m/s^2: deceleration of a stop (deadman, refused twist)
  deadman_ms: 100                 # no twist for this long: the arm stops

gripper:
  max_width: 0.08
  max_force: 70                   # N per finger
  default_force: 20
  speed: 0.1                      # m/s of opening width

poses:                            # named tool poses, pointing straight down
  home: {xyz: [0.45, 0.0, 0.40], yaw_deg: 0}
  bin_left: {xyz: [0.45, 0.42, 0.15], yaw_deg: 0}
  bin_right: {xyz: [0.45, -0.42, 0.15], yaw_deg: 0}

plugins:                          # the sandbox of every vision plugin (docs/plugins.md)
  # dir: plugins                  # the controller's plugin folder, relative to this file;
                                  # absent: the host build's target/plugins
  memory_mb: 256                  # linear memory cap per instance
  step_budget_ms: 2000            # one step longer than this is cut off and the arm stopped; a
                                  # whole-frame search (a pick's first step, or after a loss)
                                  # takes ~16 ms with the host's inference and ~0.3 s inside
                                  # the sandbox on 2 idle cores, >1 s there under load;
                                  # tracking steps ~1 and ~8 ms (docs/benchmarks.md)
  configure_budget_ms: 10000      # instantiation + configure (parsing the model, preparing
                                  # the inference for the camera's frames)

blocks:
  - {id: block01, name: red_cube, shape: cube, color: red, size_mm: [40, 40, 40], lookalike: block02}
  - {id: block02, name: red_cuboid, shape: cuboid, color: red, size_mm: [40, 60, 30], lookalike: block01, grasp_yaw_deg: 90}
  - {id: block03, name: blue_cylinder, shape: cylinder, color: blue, size_mm: [45, 45, 40], lookalike: block04}
  - {id: block04, name: blue_hexagon, shape: hexagonal prism, color: blue, size_mm: [52, 45, 40], lookalike: block03}
  - {id: block05, name: green_triangle, shape: triangular prism, color: green, size_mm: [55, 48, 30]}
  - {id: block06, name: yellow_half_cylinder, shape: half cylinder, color: yellow, size_mm: [60, 30, 30]}
  - {id: block07, name: orange_cross, shape: cross, color: orange, size_mm: [60, 60, 30]}
  - {id: block08, name: purple_l, shape: L block, color: purple, size_mm: [60, 40, 30], grasp_yaw_deg: 90}
  - {id: block09, name: pink_star, shape: star prism, color: pink, size_mm: [61, 58, 25]}
  - {id: block10, name: teal_pentagon, shape: pentagonal prism, color: teal, size_mm: [53, 51, 35]}

sim:                              # only for the simulated cell
  scene: scene.xml
  lockstep_timeout_ms: 100        # lockstep clock: wait this long for the controller per frame
  layout_area: {x: [0.33, 0.67], y: [-0.25, 0.25]}   # where a seeded reset scatters the blocks
