"""Controller math (no ROS): per-robot actuator laws now, the centralized augmented-object controller later."""
