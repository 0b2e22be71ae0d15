# expect: 8:11: needs the trained model of `pink_star`
program: needs-model
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: teach
    with: {object: pink_star, by: sim_operator}
  # taught, so the demonstration is there; but nothing trained it
  - call: pick
    with: {object: pink_star}
