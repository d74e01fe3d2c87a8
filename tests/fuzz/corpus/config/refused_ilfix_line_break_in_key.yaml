behaviors:
  P:
    "a\nb": 1
  "P\nQ": {}
