# expect: 10:18: `${demo.hover_pos}` names nothing in scope (hint: did you mean `hover_pose`?)
# expect: 12:18: `${demo.grasp_height}` is number, expected pose
program: bad-reference
cell: ../../../../cells/panda-blocks/cell.yaml
steps:
  - call: load_demo
    with: {object: red_cube}
    bind: demo
  - call: move_to
    with: {pose: "${demo.hover_pos}"}
  - call: move_to
    with: {pose: "${demo.grasp_height}"}
