"""Deformable object as finite elements (Tanner 2001 §3, eq. 22), expressed at the grasp points (§4).

Modules: ``config`` (object files), ``meshes`` / ``mesh_io`` (generated and imported meshes), ``elements``
(co-rotational beams and tetrahedra, their sections and material), ``assembly`` (the fixed CSR pattern of an
element group), ``model`` (the object: mesh, mass, gravity, grasp regions, pose), ``grasp`` (grasp maps and the
condensation at the grasp points), ``dynamics`` (generalized-α integration with prescribed or attached grasps),
``limits`` (utilization and the stress model), ``modes``; ``kernels`` and ``so3`` are the compiled kernels.

No ROS imports.  From ``mm_dynamics`` (a declared dependency: package.xml, setup.py) it uses only
``errors.ConfigError``, ``config.Reader`` / ``load_yaml`` (one reader of YAML files with one error format),
``geometry.skew``, and from ``kernels`` the numba options and cache location (``_OPTS``, the array types),
``chordal_mean_rotation_kernel`` and ``print_cache_report``; ``tests/test_packaging.py`` checks that list.
"""
