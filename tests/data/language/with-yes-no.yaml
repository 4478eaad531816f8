# 'yes' and 'no' are YAML 1.1 booleans: write true or false.
version: 1
kind: behaviours
llb:
  AnswerYes:
    action: answer_call
    with: {agree: yes}
  AnswerNo:
    action: answer_call
    with:
      agree: no
