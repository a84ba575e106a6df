"""Surface analysis as pure computation on arrays (Li et al., ICRA 2016). Imports neither py_trees nor drivers."""
