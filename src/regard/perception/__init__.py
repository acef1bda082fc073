"""Sources of PersonObservations: cameras, recorded files."""
