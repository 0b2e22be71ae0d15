program: first-pick
doc: >
  A new block on a cell that is set up (the other blocks taught, Reptile's initial weights
  meta-learned over them and cached): teach the red cube, train it (Reptile: a short
  fine-tune), shuffle the table and pick it. `cargo xtask bench first-pick` times this program
  from the operator's confirm to the fingers closed on the cube.
cell: ../cell.yaml
workspace: ../../../runs/panda-blocks
steps:
  - {call: teach, with: {object: red_cube, by: sim_operator}}
  - {call: train, with: {object: red_cube, recipe: reptile}}
  - {call: sim_shuffle, with: {object: red_cube, offset_m: 0.08, turn_deg: 45, others: 3, seed: 7}}
  - {call: pick, with: {object: red_cube}}
