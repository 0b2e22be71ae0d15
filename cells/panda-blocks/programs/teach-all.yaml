program: teach-all
doc: Teach all ten blocks, each from one demonstration by the simulator's scripted operator.
cell: ../cell.yaml
workspace: ../../../runs/panda-blocks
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
