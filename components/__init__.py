"""Components of the system and the libraries they share (runtime, robot model, scenario)."""
