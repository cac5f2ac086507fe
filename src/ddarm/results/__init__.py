"""What a run leaves: its log (recorder, metrics, provenance, file format), ring-down fits, the
one writer of a run's folder, output safety (manifests, staging) and checkpoints."""
