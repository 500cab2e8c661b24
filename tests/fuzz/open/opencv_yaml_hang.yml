%YAML:1.
  -m
'  -
