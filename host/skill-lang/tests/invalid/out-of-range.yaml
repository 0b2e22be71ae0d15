# Numbers of the right type but outside what the cell can do: refused where they are written.
program: out-of-range
cell: ../../../../cells/panda-blocks/cell.yaml
skills: [range-skills]
steps:
  - call: sim_shuffle
    with: {object: red_cube, offset_m: -5, turn_deg: 720, others: 12}
  - call: move_to
    with: {pose: {xyz: [0.45, 0.0, 2.0], yaw_deg: 0}, speed: 3}
  - call: gripper
    with: {action: close, force: 500}
  - call: pick
    with: {object: red_cube, lift_m: 50, timeout_s: -3}
  - call: raise
    with: {up: 5}
  - call: wait
    with: {seconds: -1}
# expect: 7:40: `offset_m` is -5, outside its range: 0 to 0.15 m
# expect: 7:54: `turn_deg` is 720, outside its range: 0 to 180 degrees
# expect: 7:67: `others` is 12, outside its range: 0 to 9
# expect: 9:24: [0.45, 0, 2] is outside the cell's workspace: x 0.25 to 0.75, y -0.5 to 0.5, z 0.004 to 0.65 m
# expect: 9:62: `speed` is 3, outside its range: 0.001 to 0.25 m/s
# expect: 11:34: `force` is 500, outside its range: 1 to 70 N
# expect: 13:38: `lift_m` is 50, outside its range: 0.02 to 0.3 m
# expect: 13:53: `timeout_s` is -3, outside its range: 1 to 600 s
# expect: 15:16: 5 goes through `raise`'s `up` to `lift`'s `by`, which takes 0 to 0.646 m
# expect: 5:33: 9 goes through `raise`'s default for `tall` to `lift`'s `by`, which takes 0 to 0.646 m
# expect: 17:21: `seconds` is -1, outside its range: 0 to 3600 s
