"""The Python reference of the time-domain engine: an implementation of the coupling schedule
(:mod:`floatdamp.engine.schedule`) independent of the compiled engine in ``fmu_src/native``,
which every product path steps through. The tests check the engine against it; nothing of
the product imports it."""
