# expect: a scenario must be a YAML mapping
