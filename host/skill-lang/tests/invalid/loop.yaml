# expect: skills call each other in a loop
program: loop
cell: ../../../../cells/panda-blocks/cell.yaml
skills: [loop-skills]
steps:
  - {call: ping, with: {}}
