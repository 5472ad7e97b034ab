"""Every message and enum of the coevo protos in one namespace.

    from coevo_client import pb
    spec = pb.ExperimentSpec(robot="worm5", generations=3)
    pb.COMPLETED, pb.ExperimentState.Name(4), pb.POPULATION_CONTROLLERS
"""
from typing import TYPE_CHECKING, List

from ._stubs import experiment_pb2, optimizer_pb2, robot_pb2, service_pb2, sim_pb2

if TYPE_CHECKING:  # what the loop below puts here, as type checkers read it (the .pyi stubs)
    from .v1.experiment_pb2 import *  # noqa: F401,F403
    from .v1.optimizer_pb2 import *  # noqa: F401,F403
    from .v1.robot_pb2 import *  # noqa: F401,F403
    from .v1.service_pb2 import *  # noqa: F401,F403
    from .v1.sim_pb2 import *  # noqa: F401,F403

_MODULES = (robot_pb2, sim_pb2, optimizer_pb2, experiment_pb2, service_pb2)
__all__: List[str] = []
for _module in _MODULES:
    for _name in _module.DESCRIPTOR.message_types_by_name:
        globals()[_name] = getattr(_module, _name)
        __all__.append(_name)
    for _name, _enum in _module.DESCRIPTOR.enum_types_by_name.items():
        globals()[_name] = getattr(_module, _name)
        __all__.append(_name)
        for _value in _enum.values:
            globals()[_value.name] = _value.number
            __all__.append(_value.name)
del _module, _name
