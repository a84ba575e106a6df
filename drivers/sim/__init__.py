"""The simulated world and the simulated drivers that view it. Never imports perception."""
