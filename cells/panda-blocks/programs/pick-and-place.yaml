program: pick-and-place
doc: Shuffle the table, pick the red cube wherever it now lies, and drop it in the left bin.
cell: ../cell.yaml
workspace: ../../../runs/panda-blocks
steps:
  - call: sim_shuffle
    with: {object: red_cube, offset_m: 0.08, turn_deg: 45, seed: 1}
  - call: move_to
    with: {pose: home}
  - call: pick
    with: {object: red_cube}
  - call: place
    with: {at: bin_left}
  - call: move_to
    with: {pose: home}
