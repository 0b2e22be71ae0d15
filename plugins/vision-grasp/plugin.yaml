# The manifest of a cellhost vision plugin (docs/plugins.md): installed beside its component
# by `cellhost plugin install plugins/vision-grasp/plugin.yaml --wasm <vision_grasp.wasm>`.
name: vision-grasp
version: 0.2.0
description: GraspNet, the one-shot grasp network trained by the train skill; the host's inference where it can run the model, tract inside the sandbox otherwise.
world: cellhost:vision/vision-plugin@0.3.0
needs: model                       # models/<object>.onnx, made by the train skill
config:                            # a step's `config`, e.g. '{rotation_max_deg: 0}'
  type: object
  additionalProperties: false
  properties:
    rotation_max_deg: {type: number, minimum: 0, maximum: 180, description: candidate rotations from -max to +max, degrees}
    rotation_step_deg: {type: number, minimum: 0, description: between two candidate rotations, degrees}
    confidence_floor: {type: number, description: below this score the target counts as not seen}
    keep_floor: {type: number, description: below this score a tracked target counts as lost}
    hysteresis: {type: number, minimum: 0, description: views this close to the best score at neighbouring turns are one plateau; its middle wins}
    tolerance_px: {type: number, exclusiveMinimum: 0, description: centred means this close to the image centre, pixels}
    track_radius_px: {type: number, minimum: 0, description: tracking searches this far around the last sighting, pixels; 0 the whole frame}
    inference: {enum: [auto, host, wasm], description: "the host's inference (host), tract inside the sandbox (wasm), or the host's where it can (auto)"}
    frame_size:
      description: the camera's frame size to prepare for, [width, height]; null not to
      oneOf:
        - type: "null"
        - {type: array, items: {type: integer, minimum: 1, maximum: 4096}, minItems: 2, maxItems: 2}
