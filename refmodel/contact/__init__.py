"""Contact mechanics as LIGGGHTS 3.8 computes it: kinematics, and the normal and tangential
sub-models, looked up by name in :mod:`refmodel.contact.registry`."""

from refmodel.contact.base import NormalForce, NormalModel, TangentialForce, TangentialModel
from refmodel.contact.registry import normal_model, register, tangential_model, unregister

__all__ = [
    "NormalForce",
    "NormalModel",
    "TangentialForce",
    "TangentialModel",
    "normal_model",
    "register",
    "tangential_model",
    "unregister",
]
