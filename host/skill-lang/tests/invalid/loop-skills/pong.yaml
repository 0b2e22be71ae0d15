skill: pong
doc: Calls ping.
steps:
  - call: ping
