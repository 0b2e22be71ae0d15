# expect: 6:11: needs the demonstration of `pink_star`
# expect: 6:11: needs the trained model of `pink_star`
program: needs-demo
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: pick
    with: {object: pink_star}
