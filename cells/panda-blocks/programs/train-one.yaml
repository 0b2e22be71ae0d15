program: train-one
doc: Train GraspNet for the red cube, meta-learned from the other taught blocks (run teach-all first).
cell: ../cell.yaml
workspace: ../../../runs/panda-blocks
steps:
  - call: train
    with: {object: red_cube, recipe: reptile}
