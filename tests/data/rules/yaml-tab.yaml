# A tab in the indentation.
version: 1
kind: rules
focus:
  metrics:
	item: {radius: 1.5}
