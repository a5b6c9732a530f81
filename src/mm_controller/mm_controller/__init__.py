"""Controller math (no ROS): per-robot actuator laws, the augmented-object model (eq. 23), the centralized
carry controller with its force-distribution QP, carry trajectories and stability margins."""
