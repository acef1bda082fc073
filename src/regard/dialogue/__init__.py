"""002's HRI model: engagement-timed turn taking and speech in and out."""
