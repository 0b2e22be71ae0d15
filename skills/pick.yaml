skill: pick
doc: >
  Pick a taught object wherever it lies (within 8 cm and 45 degrees of where it was taught):
  open the fingers 2 cm wider than the taught grasp (not fully: a finger would come down on
  a block beside it), go to the demonstration's hover pose, servo with the vision plugin
  until aligned, centre over the grasp point that the object's outline shows (the network's
  map may peak on a part of a large block), check that what lies under the camera has the
  object's outline and colour, descend to the demonstration's grasp height, close, lift,
  and check that it is held (as wide as taught, of its colour).
params:
  object: {type: object, doc: a taught and trained block}
  plugin: {type: plugin, default: vision-grasp, doc: an installed plugin (cellhost plugin list)}
  timeout_s: {type: number, default: 20, min: 1, max: 600, unit: s, doc: how long the servo may take}
  lift_m: {type: number, default: 0.1, min: 0.02, max: 0.3, unit: m, doc: how far to lift the block once held}
  config: {type: string, default: "", doc: "the plugin's settings, YAML, as its manifest's schema says (docs/plugins.md), e.g. '{rotation_max_deg: 0}' for no rotation search"}
steps:
  - call: load_demo
    with: {object: "${object}"}
    bind: demo
  - call: gripper
    with: {action: open, width: "${demo.open_width}"}
  - call: move_to
    with: {pose: "${demo.hover_pose}"}
  - call: servo
    with: {object: "${object}", plugin: "${plugin}", timeout_s: "${timeout_s}", config: "${config}"}
  - call: centre_on
    with: {object: "${object}"}
  - call: check_target
    with: {object: "${object}"}
  - call: descend
    with: {height: "${demo.grasp_height}"}
  - call: gripper
    with: {action: close}
  - call: lift
    with: {by: "${lift_m}"}
  - call: check_holding
    with: {object: "${object}"}
