# The manifest of a cellhost vision plugin (docs/plugins.md).
name: {{name}}
version: 0.1.0
description: Finds the taught object by its colour and centres the camera over it.
world: {{world}}
needs: demo                        # configure gets demos/<object>/frame.png
config:                            # a step's `config`, checked by `cellhost check`
  type: object
  additionalProperties: false
  properties:
    tolerance: {type: number, minimum: 0, maximum: 442, description: how far from the taught colour a pixel may be, RGB distance}
    min_pixels: {type: integer, minimum: 1, description: fewer pixels of the colour than this and the object is not seen}
    tolerance_px: {type: number, exclusiveMinimum: 0, description: centred means the object this close to the image centre, pixels}
