skill: train
doc: >
  Train GraspNet for one taught object (multi by default: the other demonstrations' frames as
  negatives; single; or reptile: meta-learned from the other demonstrations, cached, then a
  short fine-tune), check it on the cell's frames (refused, with what it found, when it fails),
  export models/<object>.onnx and its card, and log the validation accuracy.
params:
  object: {type: object, doc: a taught block}
  recipe: {type: enum, values: [single, multi, reptile], default: multi}
  seed: {type: integer, default: 0, min: 0}
steps:
  - call: train_model
    with: {object: "${object}", recipe: "${recipe}", seed: "${seed}"}
    bind: trained
  - call: log
    with: {message: "${object}: ${trained.model}, validation accuracy ${trained.validation_accuracy}"}
