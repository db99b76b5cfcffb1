"""Vehicle stage: the road surface seen by a tyre, tyre-road contact models and the
pybullet vehicles (quarter car; the trailer follows).

The contact forces are computed in numpy and applied to the rigid bodies of the
multibody engine as external forces, because Bullet's own wheel-heightfield
contact is not usable on measured roads (``../shared/notes/pybullet.md``).
"""
