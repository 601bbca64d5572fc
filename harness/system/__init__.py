"""The floating turbine as a system: the SSP/OSP archive, its co-simulation (libcosim or
fmpy), load cases, design load sets and fatigue."""
