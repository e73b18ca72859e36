"""mjilc: iterative learning control and learned friction feed-forward on MuJoCo robot joints.

Reproduces Norrlof & Gunnarsson, "An ILC approach to feed-forward friction compensation" (IFAC 2020), and extends
it. The contracts a plant, a controller, a feed-forward, an ILC update and a friction learner implement are in
`mjilc.core`; `mjilc.learn(approach, plant=..., reference=..., iterations=...)` is the iteration driver
(`mjilc.driver`), `mjilc.Approach` composes a learner from parts (`mjilc.approach`).
"""

from . import analysis, core, friction, ilc, reference
from .approach import Approach, FrictionLearner
from .controllers import PD, PID, InertiaFeedForward
from .core import Controller, FeedForward, ILCUpdate, Plant
from .driver import Learner, LearningResult, learn
from .errors import ConfigError
from .ilc import ConventionalILC, NormOptimalILC
from .loop import Episode, run_episode
from .params import ControllerParams, JointParams
from .plants import AnalyticJoint, MujocoJoint

__version__ = "0.1.0"

__all__ = [
    "AnalyticJoint", "Approach", "ConfigError", "Controller", "ControllerParams", "ConventionalILC", "Episode",
    "FeedForward", "FrictionLearner", "ILCUpdate", "InertiaFeedForward", "JointParams", "Learner", "LearningResult",
    "MujocoJoint", "NormOptimalILC", "PD", "PID", "Plant", "analysis", "core", "friction", "ilc", "learn",
    "reference", "run_episode", "__version__",
]
