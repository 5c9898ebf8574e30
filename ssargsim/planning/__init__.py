"""Grasp planners: the 7-DoF grasp, the planner registry, the oracle and the cascade."""
