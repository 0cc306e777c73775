"""Episodes: the navigation loop, the lockstep engine, planner budgets and how outcomes are counted."""
