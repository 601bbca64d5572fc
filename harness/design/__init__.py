"""Damper design: pattern search, the optimiser of a study cell, calibration against the
reference study, the sea-state design and the design metrics of an optimum."""
