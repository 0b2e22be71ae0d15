# The manifest of a cellhost vision plugin (docs/plugins.md).
name: template-match
version: 0.2.0
description: A classical baseline, normalised cross-correlation with the demonstration frame, coarse to fine.
world: cellhost:vision/vision-plugin@0.3.0
needs: demo                        # demos/<object>/frame.png, made by the teach skill
config:
  type: object
  additionalProperties: false
  properties:
    rotation_max_deg: {type: number, minimum: 0, maximum: 180}
    rotation_step_deg: {type: number, minimum: 0}
    confidence_floor: {type: number}
    keep_floor: {type: number}
    hysteresis: {type: number, minimum: 0}
    tolerance_px: {type: number, exclusiveMinimum: 0}
    track_radius_px: {type: number, minimum: 0}
