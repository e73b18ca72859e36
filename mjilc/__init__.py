"""mjilc: iterative learning control and learned friction feed-forward on a MuJoCo robot joint.

Reproduces Norrlof & Gunnarsson, "An ILC approach to feed-forward friction compensation" (IFAC 2020).
"""

from .errors import ConfigError
from .params import ControllerParams, JointParams
from .plants import AnalyticJoint, MujocoJoint, Plant

__version__ = "0.1.0"

__all__ = ["AnalyticJoint", "ConfigError", "ControllerParams", "JointParams", "MujocoJoint", "Plant", "__version__"]
