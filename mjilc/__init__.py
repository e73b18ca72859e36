"""mjilc: iterative learning control and learned friction feed-forward on a MuJoCo robot joint.

Reproduces Norrlof & Gunnarsson, "An ILC approach to feed-forward friction compensation" (IFAC 2020).
`mjilc.learn(...)` is the iteration driver; the attribute is the function, not its module, so import the
module's other names from it directly: `from mjilc.learn import Approach, Learner, LearningResult`.
"""

from . import analysis, friction, ilc, reference
from .errors import ConfigError
from .learn import Approach, LearningResult
from .learn import learn as learn  # the function shadows the module attribute on purpose: mjilc.learn(...)
from .loop import Episode, run_episode
from .params import ControllerParams, JointParams
from .plants import AnalyticJoint, MujocoJoint, Plant

__version__ = "0.1.0"

__all__ = [
    "AnalyticJoint", "Approach", "ConfigError", "ControllerParams", "Episode", "JointParams", "LearningResult",
    "MujocoJoint", "Plant", "analysis", "friction", "ilc", "learn", "reference", "run_episode", "__version__",
]
