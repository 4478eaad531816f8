# yaml-language-server: $schema=../../schemas/rules.json
# The Selector of the fetch example: fetch until one item is held.
version: 1
kind: rules
imports: [fetch-behaviours.yaml]
focus: {enabled: false}

selector:
  initial: fetching
  states:
    fetching:
      rules:
        - {when: "var.fetched == 0", run: FETCH}
