"""The free-decay objective behind one backend protocol: the closed form (exact), the
physics core's time simulation (core), and the Python or native FMUs run through fmpy."""
