# 'yes' as a key of a 'with:' block is read as the boolean true, not the word.
version: 1
kind: behaviours
llb:
  Answer:
    action: protocol_answer
    with:
      yes: true
