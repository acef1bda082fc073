"""The real-time loop that wires the stages at their rates, clocks, recording and replay."""
