"""Element formulations: each module has its node diagram, shape functions and kernel."""
