"""Decision modules shipped with prism-plan: the reference A* and OMPL's planners."""
