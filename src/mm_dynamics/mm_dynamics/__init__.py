"""Mobile manipulator dynamics with nonholonomic wheels on Pinocchio (Tanner 2001 §2). No ROS imports.

Typical use::

    from mm_dynamics.config import load_robot_spec
    from mm_dynamics.model import build_mobile_manipulator
    from mm_dynamics.dynamics import forward_dynamics, operational_space
    from mm_dynamics.state import RobotData, evaluate

    mm = build_mobile_manipulator(load_robot_spec("config/robots/example1_tricycle_arm.yaml"))  # constant model
    data = evaluate(mm, RobotData(mm), mm.neutral_seed(), eta)     # one state, evaluated once
    qdot, eta_dot = forward_dynamics(mm, data, u)
    osp = operational_space(mm, data)
"""
