# expect: 7:12: `pick` has no parameter `objekt` (hint: did you mean `object`?)
# expect: 6:11: `pick` needs `object` (object)
program: unknown-parameter
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: pick
    with: {objekt: red_cube}
