# expect: 6:8: not YAML
program: not-yaml
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: pick
   with: {object: red_cube}
