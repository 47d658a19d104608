"""Door-opening application: mobile manipulator + door plant, planner, controllers."""
