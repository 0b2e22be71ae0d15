skill: teach
doc: >
  Teach one object from a single demonstration: the gripper is guided to its grasp pose (by a
  person with the teach pendant, or by the simulator's scripted operator), the host records that
  pose, rises to the hover height and captures one frame into demos/<object>/.
params:
  object: {type: object, doc: the block to teach}
  by: {type: enum, values: [pendant, sim_operator], default: pendant, doc: who guides the gripper}
steps:
  - call: gripper
    with: {action: open}
  - call: guide
    with: {object: "${object}", by: "${by}"}
    bind: guided
  - call: record_demo
    with: {object: "${object}", grasp_pose: "${guided.grasp_pose}"}
    bind: demo
  - call: log
    with: {message: "taught ${object}: ${demo.dir}"}
