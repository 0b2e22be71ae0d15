program: sort
doc: Sort three blocks into the bins, red ones left, the others right.
cell: ../cell.yaml
workspace: ../../../runs/panda-blocks
steps:
  - {call: pick, with: {object: red_cube}}
  - {call: place, with: {at: bin_left}}
  - {call: pick, with: {object: red_cuboid}}
  - {call: place, with: {at: bin_left}}
  - {call: pick, with: {object: blue_hexagon}}
  - {call: place, with: {at: bin_right}}
  - {call: move_to, with: {pose: home}}
