behaviors:
  ? [x]
  : 1
