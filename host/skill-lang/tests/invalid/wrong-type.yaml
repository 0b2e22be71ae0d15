# expect: 6:41: expected number, found `soon`
program: wrong-type
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: pick
    with: {object: red_cube, timeout_s: soon}
