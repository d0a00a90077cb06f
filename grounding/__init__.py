"""pragmata's grounding: robots, SAPIEN simulation, template bodies, backtracking."""
