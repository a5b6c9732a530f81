"""Element groups: co-rotational linear tetrahedra (``tet``) and 3D frame elements (``beam``).

Every group follows :class:`mm_object_fem.elements.base.ElementGroup`.
"""
