"""What the robot does next: 001's selection machine and 000's goal-conditioned modulation."""
