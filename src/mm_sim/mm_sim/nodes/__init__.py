"""The node graph: thin rclpy adapters over the core (``mm_sim.team``, ``mm_controller``, ``mm_object_fem``).

robot_sim (one process per robot, namespace /mmK), object_sim, controller, stability_monitor, recorder;
started together by ``mm launch`` (``mm_sim.launch``).  Topics and layouts: ``mm_sim.graph``.
"""
