"""Deformable object as finite elements (Tanner 2001 §3, eq. 22), expressed at the grasp points (§4).

No ROS imports.  The elements, grasp regions, condensation and time integration arrive with the
deformable-object issue; this package is installed now so the workspace layout is final.
"""
