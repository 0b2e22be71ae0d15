skill: raise
doc: Lift by a height the caller gives; no range of its own, so lift's applies.
params:
  up: {type: number}
  tall: {type: number, default: 9}
steps:
  - call: lift
    with: {by: "${up}"}
  - call: lift
    with: {by: "${tall}"}
