# expect: 5:1: a program has no field `stpes` (hint: did you mean `steps`?)
# expect: 3:1: a program needs `steps`
program: unknown-field
cell: ../../../../cells/panda-blocks/cell.yaml
stpes:
  - call: pick
    with: {object: red_cube}
