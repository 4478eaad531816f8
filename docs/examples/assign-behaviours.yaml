# yaml-language-server: $schema=../../schemas/behaviours.json
# A protocol that starts and stops a behaviour through the Selector (docs/authoring.md,
# section 5): a boss assigns a task by broadcast, a worker's transition sets the
# variable `task`, and a rule of the Selector reads it (assign-rules.yaml).
version: 1
kind: behaviours
messages:
  assignment:
    doc: do this task
    fields: {job: id, what: str}
  cancel:
    doc: stop what I asked
    fields: {job: id}
variables:
  task: {kind: str, doc: what the last assignment asked of me}
protocols:
  assign:
    conversation: job
    roles:
      boss:
        initial: quiet
        states:
          quiet:
            transitions:
              - input: assign
                do: [open, {send: {message: assignment, to: broadcast, fields: {what: "'fetch'"}}}]
                goto: assigned
          assigned:
            transitions:
              - input: cancel
                do: [{send: {message: cancel, to: broadcast}}]
                goto: quiet
              - {after: 120, goto: quiet}
      worker:
        initial: idle
        states:
          idle:
            transitions:
              - message: assignment         # start: the Selector runs FETCH
                conversation: any
                do: [join, {set: {task: msg.what}}]
                goto: busy
          busy:
            transitions:
              - message: cancel              # stop: FETCH's rule no longer holds
                from: peer
                do: [{set: {task: none}}]
                goto: idle
              - {after: 120, do: [{set: {task: none}}], goto: idle}
llb:
  Assign: {action: protocol_input, with: {protocol: assign, role: boss, input: assign}}
  FETCH: {action: move_to_nearest, with: {type: item}}
