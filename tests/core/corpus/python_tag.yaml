# expect: could not determine a constructor for the tag 'tag:yaml.org,2002:python/object/apply:os.system'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
description: !!python/object/apply:os.system ["echo hi"]
