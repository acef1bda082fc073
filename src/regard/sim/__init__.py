"""The built-in simulated world: participants and people who react to the robot."""
