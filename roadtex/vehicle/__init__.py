"""Vehicle stage: the road surface seen by a tyre and the tyre-road contact model.

The contact forces are computed in numpy and are meant to be applied to rigid
bodies of a multibody engine (pybullet) as external forces, because Bullet's
own wheel-heightfield contact is not usable on measured roads (see
``/work/shared/notes/pybullet.md``).
"""
