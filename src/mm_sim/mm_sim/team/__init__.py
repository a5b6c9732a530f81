"""The team of mobile manipulators and the deformable object as one system (Tanner 2001 §4), without ROS.

- :mod:`.exchange`: the plain data records robots and the object exchange every macro step.
- :mod:`.robot_side` / :mod:`.object_side`: the two halves of the co-simulation.
- :mod:`.coupled`: the team simulation — co-simulation, the monolithic (strongly coupled) reference and
  the bare motion/force exchange kept for comparison.
- :mod:`.startup`: scenario → the run's start-up, built once (static equilibrium, N_min, the carry model),
  saved and loaded bit for bit; :mod:`.assembly`: its parts (robots, object, controller, monitor).
- :mod:`.monitor`: stability margins, levels and events from robot states; :mod:`.safety`: a robot's link
  to the team controller (timeout, fault mode, resume); :mod:`.observe`: what is reported about the object.
"""
