# expect: 6:20: the cell has no object `red_cueb` (hint: did you mean `red_cube`?)
program: unknown-object
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: pick
    with: {object: red_cueb}
