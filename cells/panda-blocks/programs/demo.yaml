program: demo
doc: >
  The whole workflow in one program (`cargo xtask demo`): teach all ten blocks, train GraspNet
  for the red cube from its one demonstration (the others' positives as negatives), shuffle the
  table (the cube moved up to 8 cm and turned up to 45 degrees, its look-alike beside it), pick
  it and drop it in the left bin.
cell: ../cell.yaml
workspace: ../../../runs/demo
steps:
  - {call: teach, with: {object: red_cube, by: sim_operator}}
  - {call: teach, with: {object: red_cuboid, by: sim_operator}}
  - {call: teach, with: {object: blue_cylinder, by: sim_operator}}
  - {call: teach, with: {object: blue_hexagon, by: sim_operator}}
  - {call: teach, with: {object: green_triangle, by: sim_operator}}
  - {call: teach, with: {object: yellow_half_cylinder, by: sim_operator}}
  - {call: teach, with: {object: orange_cross, by: sim_operator}}
  - {call: teach, with: {object: purple_l, by: sim_operator}}
  - {call: teach, with: {object: pink_star, by: sim_operator}}
  - {call: teach, with: {object: teal_pentagon, by: sim_operator}}
  - {call: train, with: {object: red_cube}}
  - {call: sim_shuffle, with: {object: red_cube, offset_m: 0.08, turn_deg: 45, seed: 1}}
  - {call: move_to, with: {pose: home}}
  - {call: pick, with: {object: red_cube}}
  - {call: place, with: {at: bin_left}}
  - {call: move_to, with: {pose: home}}
  - {call: log, with: {message: "the red cube is in the left bin"}}
