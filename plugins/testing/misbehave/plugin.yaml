# A plugin for the host's own tests: it misbehaves as its config asks (src/lib.rs).
name: misbehave
version: 0.1.0
description: Traps, loops, allocates without end or answers NaN on request; for the sandbox tests.
world: cellhost:vision/vision-plugin@0.2.0   # the previous version: the host adapts it
needs: demo
config:
  type: string
  description: "how to misbehave: trap, loop, bomb, nan, error, read, configure-loop, turn, hostile-views, count; anything else a well-formed answer"
