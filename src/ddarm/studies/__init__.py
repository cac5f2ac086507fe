"""Studies that run the loop and the models together: analyze (margins of a scenario's loop),
identify (the plant's parameters from a run), linearize (the MuJoCo plant in contact),
convergence (timestep studies)."""
