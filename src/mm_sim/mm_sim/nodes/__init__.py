"""The node graph: thin rclpy adapters over the core (``mm_sim.team``, ``mm_controller``, ``mm_object_fem``).

robot_sim (one process per robot, namespace /mmK), object_sim, controller, stability_monitor, recorder;
started together by ``mm launch`` (``mm_sim.launch``).  Topics, layouts and message builders: ``mm_sim.topics``; each node
builds its part from the run's start-up (``mm_sim.team.startup``, ``mm_sim.team.assembly``).
"""
