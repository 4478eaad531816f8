robot:
	name: scout
