# expect: 4:1: `cell` given twice
program: duplicate-key
cell: ../../../../cells/panda-blocks/cell.yaml
cell: other.yaml
steps:
  - {call: move_to, with: {pose: home}}
