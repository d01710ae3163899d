# expect: 1:1: a task file must be a mapping of sections (name, robot, states, ...)
- robot: adeptone
- states: {}
