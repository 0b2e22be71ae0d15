# expect: 7:11: `move_to` has no result to bind
program: bind-nothing
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: move_to
    with: {pose: home}
    bind: where
