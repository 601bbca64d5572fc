"""Building the FMUs: the Python FMUs (pythonfmu, with their compiled guard), the native C
FMUs (FMI 2.0 and 3.0, Linux and Windows binaries, sources), the turbine FMUs, and ROSCO's
controller they carry."""
