"""Mesh solids and booleans (manifold3d): the numeric route for stud areas.

:mod:`~headopt.geometry.meshes` builds the solids (elliptical spike, cone and pyramid
studs, trunk cylinder) and measures projected areas; :mod:`~headopt.geometry.stud_areas`
computes the embedded areas of one stud or a whole roller and tabulates stud shapes with
no closed form for :func:`headopt.laws.feeding.roller_contact_areas`.
"""
