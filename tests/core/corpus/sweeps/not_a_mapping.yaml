# expect: a sweep file must be a YAML mapping
- name: s
