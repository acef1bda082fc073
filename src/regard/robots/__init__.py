"""Robot adapters that turn motor frames and behaviour levels into motion and sound."""
