skill: ping
doc: Calls pong.
steps:
  - call: pong
