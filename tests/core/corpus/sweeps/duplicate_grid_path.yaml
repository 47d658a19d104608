# expect: duplicate_grid_path.yaml:6: duplicate key 'components.g.parameters.k' (first at line 5)
name: s
scenario: scenario_base.yaml
grid:
  components.g.parameters.k: [1, 2]
  components.g.parameters.k: [3, 4]
