"""pragmata's reasoner: action templates, PDDL from the world graph, planners, the plan-ground-replan loop."""
