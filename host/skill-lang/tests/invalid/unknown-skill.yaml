# expect: 7:11: no primitive or skill `pikc` (hint: did you mean `pick`?)
program: unknown-skill
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: move_to
    with: {pose: home}
  - call: pikc
    with: {object: red_cube}
