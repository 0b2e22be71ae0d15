skill: place
doc: >
  Put down what the gripper holds: move to a named or taught pose, open, and retreat upwards
  (record and replay, as cobots do today).
params:
  at: {type: pose, doc: "a named pose of the cell, or {xyz, yaw_deg}"}
  retreat_m: {type: number, default: 0.1, min: 0, max: 0.3, unit: m}
steps:
  - call: move_to
    with: {pose: "${at}"}
  - call: gripper
    with: {action: open}
  - call: lift
    with: {by: "${retreat_m}"}
