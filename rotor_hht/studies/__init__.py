"""Studies over the rotor model (parameter maps, evaluations); each module runnable with -m."""
