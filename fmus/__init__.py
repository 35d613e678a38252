"""hydrocosim FMUs: the physics of the paper and the three FMI co-simulation shells over it."""
