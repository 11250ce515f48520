"""Pictures of plans, graphs, solutions and missions (matplotlib, Agg backend)."""
