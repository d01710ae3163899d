# Shared blocks for layered tasks: an included file holds variables, detectors and
# behaviour templates; the including file's own entries win.
variables: {thickness: 11 mm, layer: 1}
detectors:
  contact: {signal: fz, above: 25 N, hold: 10 ms}
  too_long: {after: 60 s}
behaviours:
  move_down: {skill: press, params: {axis: z, force: -30 N}}
