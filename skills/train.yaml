skill: train
doc: >
  Train GraspNet for one taught object (single, multi, or reptile: meta-learned from the other
  demonstrations, cached), export models/<object>.onnx and its card, and log the validation
  accuracy.
params:
  object: {type: object, doc: a taught block}
  recipe: {type: enum, values: [single, multi, reptile], default: reptile}
  seed: {type: integer, default: 0}
steps:
  - call: train_model
    with: {object: "${object}", recipe: "${recipe}", seed: "${seed}"}
    bind: trained
  - call: log
    with: {message: "${object}: ${trained.model}, validation accuracy ${trained.validation_accuracy}"}
