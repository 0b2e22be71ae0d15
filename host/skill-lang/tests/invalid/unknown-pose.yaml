# expect: 6:16: the cell has no named pose `bin_lef` (hint: did you mean `bin_left`?)
program: unknown-pose
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: place
    with: {at: bin_lef}
