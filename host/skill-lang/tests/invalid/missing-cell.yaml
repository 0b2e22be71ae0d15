# expect: 3:7: the cell:
program: missing-cell
cell: no-such-cell.yaml
steps:
  - {call: move_to, with: {pose: home}}
