version: 1
kind: ru​les
