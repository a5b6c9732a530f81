"""The team of mobile manipulators and the deformable object as one system (Tanner 2001 §4), without ROS.

- :mod:`.exchange`: the plain data records robots and the object exchange every macro step.
- :mod:`.robot_side` / :mod:`.object_side`: the two halves of the co-simulation.
- :mod:`.coupled`: the team simulation — co-simulation, the monolithic (strongly coupled) reference and
  the bare motion/force exchange kept for comparison.
- :mod:`.assembly`: scenario → initial static equilibrium, controllers and both halves.
"""
