# 'yes' and 'no' are YAML 1.1 booleans: write true or false.
version: 1
kind: behaviours
imports: [../../../behaviours/recruit.yaml]
llb:
  AnswerYes:
    action: protocol_answer
    with: {protocol: recruit, role: volunteer, agree: yes}
  AnswerNo:
    action: protocol_answer
    with:
      protocol: recruit
      role: volunteer
      agree: no
